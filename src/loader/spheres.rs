//! Sphere lists for `shape = "spheres"`: a plain text file of one sphere per line,
//! `x y z r` (centre and radius, scene units), separated by spaces or tabs. `#` starts a
//! comment; blank lines are skipped. Every sphere becomes an object of its own, exactly as
//! if it had its own `[[object]]` table, so the BVH and the image are the same; only the
//! parse is cheaper. The 597 871 spheres of sphereflake level 6 load and build in 1.8 s
//! and 300 MiB peak (3c3d078; 3.0 s and 393 MiB before that commit's faster BVH build)
//! against 11.5 s and 2.0 GiB for its 73 MB TOML form (toml's parse tree was most of
//! both); what remains is mostly the BVH build.
//!
//! Errors give the file, the line and the column (1-based, in characters) of the field.

use std::path::Path;

use crate::math::Vec3;

/// One sphere of a list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ListedSphere {
    /// Centre (scene units, before the object's transform).
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f64,
}

/// Read a sphere list file; errors name the file.
pub fn load_spheres(path: &Path) -> Result<Vec<ListedSphere>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_spheres(&text).map_err(|(line, col, msg)| format!("{}:{line}:{col}: {msg}", path.display()))
}

/// Parse the text of a sphere list: the spheres, or (line, column, message), the place
/// found by the scene's own `line_col` only when there is an error.
pub fn parse_spheres(text: &str) -> Result<Vec<ListedSphere>, (usize, usize, String)> {
    let fail = |offset: usize, msg: String| {
        let (line, col) = super::line_col(text, offset);
        Err((line, col, msg))
    };
    let mut out = Vec::new();
    let mut line_start = 0; // byte offset of the line in `text`
    for piece in text.split_inclusive('\n') {
        let raw = piece.strip_suffix('\n').unwrap_or(piece);
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        let line = raw.split('#').next().unwrap_or("");
        let mut v = [0.0; 4];
        let mut count = 0;
        let mut pos = 0; // byte offset of the search in `line`
        while let Some(start) = line[pos..].find(|c: char| !c.is_ascii_whitespace()).map(|s| pos + s) {
            let end = line[start..].find(|c: char| c.is_ascii_whitespace()).map_or(line.len(), |e| start + e);
            let (at, field) = (line_start + start, &line[start..end]);
            if count == 4 {
                return fail(at, format!("extra field \"{field}\" (a line is `x y z r`)"));
            }
            let Ok(x) = field.parse::<f64>() else {
                return fail(at, format!("\"{field}\" is not a number"));
            };
            if !x.is_finite() {
                return fail(at, format!("{field} is not finite"));
            }
            if count == 3 && x <= 0.0 {
                return fail(at, format!("radius must be > 0 (got {field})"));
            }
            v[count] = x;
            count += 1;
            pos = end;
        }
        match count {
            0 => {}
            4 => out.push(ListedSphere { center: Vec3::new(v[0], v[1], v[2]), radius: v[3] }),
            _ => {
                let at = line_start + line.trim_end().len();
                return fail(at, format!("{count} numbers where a line needs 4 (`x y z r`)"));
            }
        }
        line_start += piece.len();
    }
    if out.is_empty() {
        return fail(0, "no spheres in the file (one per line: `x y z r`)".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_comments_and_blank_lines() {
        let s = parse_spheres("# flake\n0 0 0 0.5\n\n  1.5\t-2 3e-1 0.25 # child\n").unwrap();
        assert_eq!(
            s,
            vec![
                ListedSphere { center: Vec3::ZERO, radius: 0.5 },
                ListedSphere { center: Vec3::new(1.5, -2.0, 0.3), radius: 0.25 },
            ]
        );
        // The numbers are Rust's correctly rounded parse, as TOML's are.
        assert_eq!(s[1].center.z.to_bits(), 0.3f64.to_bits());
    }

    #[test]
    fn errors_give_line_and_column_of_the_field() {
        let e = |t: &str| parse_spheres(t).unwrap_err();
        assert_eq!(e("0 0 0 1\n0 0 x 1\n"), (2, 5, "\"x\" is not a number".into()));
        assert_eq!(e("0 0 0 -1\n"), (1, 7, "radius must be > 0 (got -1)".into()));
        assert_eq!(e("0 0 0 0\n"), (1, 7, "radius must be > 0 (got 0)".into()));
        assert_eq!(e("0 0 inf 1\n"), (1, 5, "inf is not finite".into()));
        assert_eq!(e("0 0 0 1 2\n"), (1, 9, "extra field \"2\" (a line is `x y z r`)".into()));
        assert_eq!(e("1 2 3   # no radius\n"), (1, 6, "3 numbers where a line needs 4 (`x y z r`)".into()));
        assert_eq!(e("# only a comment\n\n"), (1, 1, "no spheres in the file (one per line: `x y z r`)".into()));
        assert_eq!(e("0 0 0 1\n0 0 0 1 \u{e9}\n"), (2, 9, "extra field \"\u{e9}\" (a line is `x y z r`)".into()));
    }
}
