//! What a scene's geometry costs: instance and triangle counts, bytes of geometry and of
//! the BVHs computed from the data structures' sizes, BVH build times, and the process's
//! peak resident memory (Linux `VmHWM`), for `prism render --stats`.
//!
//! Shared meshes (one `Arc<MeshData>` named by several objects) are counted once in
//! "unique" figures and bytes, and once per object in "instanced" triangles.

use std::collections::HashSet;
use std::mem::size_of;
use std::sync::Arc;
use std::time::Duration;

use super::{Object, Scene};
use crate::math::Transform;
use crate::shapes::{MeshData, Shape};

/// Sizes and build times of a scene's geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GeometryReport {
    /// Objects in the top-level BVH.
    pub objects: usize,
    /// Objects that are meshes (each an instance of one shared mesh).
    pub mesh_instances: usize,
    /// Distinct meshes.
    pub unique_meshes: usize,
    /// Triangles stored: each distinct mesh once (single triangles count one each).
    pub unique_triangles: u64,
    /// Triangles in the scene once every instance is counted.
    pub instanced_triangles: u64,
    /// Bytes of vertex and triangle data, the object array and transforms.
    pub geometry_bytes: usize,
    /// Bytes of all BVHs (the distinct meshes' and the top level).
    pub bvh_bytes: usize,
    /// Build time of the distinct meshes' BVHs, summed.
    pub mesh_build: Duration,
    /// Build time of the top-level BVH.
    pub top_build: Duration,
}

impl GeometryReport {
    /// Geometry and BVH bytes together.
    pub fn total_bytes(&self) -> usize {
        self.geometry_bytes + self.bvh_bytes
    }
}

impl Scene {
    /// Count and measure the scene's geometry.
    pub fn geometry_report(&self) -> GeometryReport {
        let mut r = GeometryReport {
            objects: self.objects.len(),
            geometry_bytes: self.objects.capacity() * size_of::<Object>(),
            bvh_bytes: self.bvh.heap_bytes(),
            top_build: self.top_build_time,
            ..Default::default()
        };
        let mut seen: HashSet<*const MeshData> = HashSet::new();
        let mut unique = |r: &mut GeometryReport, d: &Arc<MeshData>| {
            if seen.insert(Arc::as_ptr(d)) {
                r.unique_meshes += 1;
                r.unique_triangles += d.triangle_count() as u64;
                r.geometry_bytes += d.geometry_bytes();
                r.bvh_bytes += d.bvh().heap_bytes();
                r.mesh_build += d.build_time();
            }
        };
        // A transform shared by several objects (a sphere list's) counts once.
        let mut seen_transforms: HashSet<*const Transform> = HashSet::new();
        for o in &self.objects {
            if let Some(t) = &o.transform {
                if seen_transforms.insert(Arc::as_ptr(t)) {
                    r.geometry_bytes += size_of::<Transform>();
                }
            }
            match &o.shape {
                Shape::Mesh(m) => {
                    r.mesh_instances += 1;
                    r.instanced_triangles += m.data().triangle_count() as u64;
                    unique(&mut r, m.data());
                }
                Shape::MeshTriangle(t) => {
                    // One triangle of a shared mesh, whose triangles count as unique once.
                    r.instanced_triangles += 1;
                    unique(&mut r, &t.mesh);
                }
                Shape::Triangle(_) => {
                    r.unique_triangles += 1;
                    r.instanced_triangles += 1;
                }
                _ => {}
            }
        }
        r
    }
}

/// Peak resident set size of this process in bytes (`VmHWM` of `/proc/self/status`), or
/// `None` where that file does not exist (not Linux).
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    parse_vm_hwm(&status)
}

/// The `VmHWM:  1234 kB` line of a status file, in bytes.
fn parse_vm_hwm(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let mut it = line["VmHWM:".len()..].split_whitespace();
    let kb: u64 = it.next()?.parse().ok()?;
    (it.next() == Some("kB")).then_some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vm_hwm_line() {
        let s = "Name:\tprism\nVmPeak:\t  300 kB\nVmHWM:\t    4567 kB\nVmRSS:\t 12 kB\n";
        assert_eq!(parse_vm_hwm(s), Some(4567 * 1024));
        assert_eq!(parse_vm_hwm("VmRSS: 12 kB\n"), None);
        assert_eq!(parse_vm_hwm("VmHWM: x kB\n"), None);
        if cfg!(target_os = "linux") {
            // This test process has touched at least a megabyte.
            assert!(peak_rss_bytes().unwrap() > 1 << 20);
        }
    }
}
