//! How a scene file asks to be rendered, besides what it contains: its
//! anti-aliasing (`antialias = "ssaa:4:tent"`, `seed = 7`). Both 2D and 3D
//! files take these keys; the command line overrides them.

use serde::Deserialize;
use toml::Spanned;

use super::source::SceneError;
use crate::aa::{Antialias, Method};

/// The render settings of one scene file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// None: the file names no method (the renderer's default applies).
    pub antialias: Option<Method>,
    pub seed: Option<u64>,
}

impl Settings {
    /// The anti-aliasing to use: `method`/`seed` given on the command line
    /// win over the file's.
    pub fn antialias(&self, method: Option<Method>, seed: Option<u64>) -> Antialias {
        let mut aa = Antialias::new(method.or(self.antialias.clone()).unwrap_or(Method::None));
        if let Some(s) = seed.or(self.seed) {
            aa.seed = s;
        }
        aa
    }
}

#[derive(Deserialize)]
struct Raw {
    antialias: Option<Spanned<toml::Value>>,
    seed: Option<Spanned<toml::Value>>,
}

/// Reads the settings keys of scene text (other keys are the scene
/// parsers' business); `file` names the file in errors.
pub fn parse(text: &str, file: &str) -> Result<Settings, SceneError> {
    let Ok(raw) = toml::from_str::<Raw>(text) else {
        // Not a TOML table: the scene parser reports the syntax error.
        return Ok(Settings::default());
    };
    let at = |s: &Spanned<toml::Value>| {
        let (line, column) = line_column(text, s.span().start);
        format!("line {line}, column {column}")
    };
    let antialias =
        match &raw.antialias {
            None => None,
            Some(v) => match v.get_ref() {
                toml::Value::String(s) => Some(s.parse::<Method>().map_err(|e| {
                    SceneError::invalid(file, "antialias", format!("{}: {e}", at(v)))
                })?),
                _ => {
                    return Err(SceneError::invalid(
                        file,
                        "antialias",
                        format!("{}: expected a string such as \"ssaa:4\"", at(v)),
                    ))
                }
            },
        };
    let seed = match &raw.seed {
        None => None,
        Some(v) => match v.get_ref() {
            toml::Value::Integer(i) if *i >= 0 => Some(*i as u64),
            _ => {
                return Err(SceneError::invalid(
                    file,
                    "seed",
                    format!("{}: expected a non-negative integer", at(v)),
                ))
            }
        },
    };
    Ok(Settings { antialias, seed })
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_rejects() {
        let s = parse(
            "width = 4\nantialias = \"ssaa:3:tent\"\nseed = 9\n",
            "a.toml",
        )
        .unwrap();
        assert_eq!(
            s.antialias.unwrap().to_owned(),
            "ssaa:3:tent".parse().unwrap()
        );
        assert_eq!(s.seed, Some(9));
        let e = parse("antialias = \"ssaa:99\"\n", "a.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("a.toml: antialias: line 1, column 13: "),
            "{e}"
        );
        let e = parse("antialias = 4\n", "a.toml").unwrap_err().to_string();
        assert!(e.contains("expected a string"), "{e}");
        let e = parse("seed = -1\n", "a.toml").unwrap_err().to_string();
        assert!(e.starts_with("a.toml: seed: "), "{e}");
        assert_eq!(parse("width = 4\n", "a.toml").unwrap(), Settings::default());
    }
}
