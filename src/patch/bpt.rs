//! The `.bpt` patch format: the number of patches, then per patch a line
//! `3 3` (the degrees) and 16 lines `x y z` of control points in row-major
//! order. Blank lines are skipped; anything else malformed is an error naming
//! the line.

use std::path::Path;

use glam::DVec3;

use super::{Patch, PatchError};

/// Most patches one file may hold.
pub const MAX_PATCHES: usize = 100_000;

/// Reads a `.bpt` file; errors name `file` as given.
pub fn read(path: &Path, file: &str) -> Result<Vec<Patch>, PatchError> {
    let text = std::fs::read_to_string(path).map_err(|e| PatchError::Io {
        file: file.to_string(),
        message: e.to_string(),
    })?;
    parse(&text, file)
}

/// Parses `.bpt` text.
pub fn parse(text: &str, file: &str) -> Result<Vec<Patch>, PatchError> {
    let err = |line: usize, message: String| PatchError::Bpt {
        file: file.to_string(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let last = text.lines().count().max(1);
    let mut next = |what: &str| {
        lines
            .next()
            .ok_or_else(|| err(last, format!("the file ends where {what} was expected")))
    };
    let (n_line, first) = next("the number of patches")?;
    let count: usize = first.parse().map_err(|_| {
        err(
            n_line,
            format!("expected the number of patches, found `{first}`"),
        )
    })?;
    if count == 0 || count > MAX_PATCHES {
        return Err(err(
            n_line,
            format!("the number of patches must be in 1..={MAX_PATCHES}, got {count}"),
        ));
    }
    let mut patches = Vec::with_capacity(count);
    for k in 0..count {
        let (l, degrees) = next(&format!("patch {}'s `3 3` line", k + 1))?;
        let d: Vec<&str> = degrees.split_whitespace().collect();
        if d != ["3", "3"] {
            return Err(err(
                l,
                format!(
                    "patch {}: expected the degrees `3 3` (bicubic), found `{degrees}`",
                    k + 1
                ),
            ));
        }
        let mut points = Vec::with_capacity(16);
        for i in 0..16 {
            let (l, text) = next(&format!("control point {} of patch {}", i + 1, k + 1))?;
            let fields: Vec<&str> = text.split_whitespace().collect();
            if fields.len() != 3 {
                return Err(err(
                    l,
                    format!(
                        "patch {}, control point {}: expected 3 numbers `x y z`, found {}",
                        k + 1,
                        i + 1,
                        fields.len()
                    ),
                ));
            }
            let mut q = [0.0; 3];
            for (j, f) in fields.iter().enumerate() {
                let v: f64 = f.parse().map_err(|_| {
                    err(
                        l,
                        format!("{}: `{f}` is not a number", "xyz".as_bytes()[j] as char),
                    )
                })?;
                if !v.is_finite() || v.abs() > crate::scene::mesh::MAX_COORDINATE {
                    return Err(err(
                        l,
                        format!(
                            "{}: {f} is not a finite number within 1e12",
                            "xyz".as_bytes()[j] as char
                        ),
                    ));
                }
                q[j] = v;
            }
            points.push(DVec3::from_array(q));
        }
        patches.push(Patch::from_points(&points));
    }
    if let Some((l, extra)) = lines.next() {
        return Err(err(
            l,
            format!("unexpected text after the last patch: `{extra}`"),
        ));
    }
    Ok(patches)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(points: &str) -> String {
        format!("1\n3 3\n{points}")
    }

    fn grid() -> String {
        (0..16)
            .map(|k| format!("{} {} 0\n", k / 4, k % 4))
            .collect()
    }

    #[test]
    fn reads_a_patch() {
        let p = parse(&one(&grid()), "a.bpt").unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].p[2][1], DVec3::new(2.0, 1.0, 0.0));
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let bad = grid().replacen("1 1 0", "1 nan 0", 1);
        let e = parse(&one(&bad), "a.bpt").unwrap_err().to_string();
        assert_eq!(
            e,
            "a.bpt: line 8: y: nan is not a finite number within 1e12"
        );
        let e = parse(&one(&grid().replacen("1 1 0", "1 inf 0", 1)), "a.bpt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("a.bpt: line 8: y:"), "{e}");
        let e = parse("1\n3 2\n", "a.bpt").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("`3 3`"), "{e}");
        let e = parse(&one("0 0 0\n"), "a.bpt").unwrap_err().to_string();
        assert!(e.contains("ends where control point 2 of patch 1"), "{e}");
        let e = parse("two\n", "a.bpt").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        let e = parse(&one(&grid().replacen("1 1 0", "1 1", 1)), "a.bpt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 8") && e.contains("3 numbers"), "{e}");
        let e = parse(&format!("{}junk\n", one(&grid())), "a.bpt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 19"), "{e}");
        assert!(parse("0\n", "a.bpt").is_err());
    }
}
