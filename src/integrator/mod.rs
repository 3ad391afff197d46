//! Integrators: the Whitted ray tree and its recorder.
pub mod ray_tree;
pub mod whitted;

pub use ray_tree::{NoTree, RayKind, RayTreeSink, Recorder};
pub(crate) use whitted::v3_versions;
pub use whitted::{
    trace_stack_bytes, Levels, MediumStack, PacketRays, Packets, Whitted, WhittedOptions, MAX_DEPTH, PACKET_LANES,
    PACKET_MAX_DEPTH,
};
