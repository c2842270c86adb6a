//! Diagnostics for user files: `FILE:LINE:COL: message`, shared by model and lesson loading.

use std::fmt;

/// One problem in a user's file. Lines and columns are 1-based (columns count characters).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    pub file: String,
    pub line: usize,
    pub col: usize,
    pub message: String,
    pub warning: bool,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = if self.warning { "warning: " } else { "" };
        write!(
            f,
            "{}:{}:{}: {kind}{}",
            self.file, self.line, self.col, self.message
        )
    }
}

/// A source text with its file name, for turning byte offsets into line:col.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl Source<'_> {
    /// 1-based (line, column) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or(self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before[line_start..].chars().count() + 1;
        (line, col)
    }

    /// An error at a byte offset.
    pub fn error(&self, offset: usize, message: impl Into<String>) -> Diagnostic {
        let (line, col) = self.line_col(offset);
        Diagnostic {
            file: self.file.to_string(),
            line,
            col,
            message: message.into(),
            warning: false,
        }
    }

    /// Turns a `toml` error (syntax, unknown key, wrong type) into a diagnostic with a
    /// "did you mean" hint for unknown keys.
    pub fn toml_error(&self, e: &toml::de::Error) -> Diagnostic {
        let offset = e.span().map_or(0, |s| s.start);
        self.error(offset, tidy_toml_message(e.message()))
    }
}

/// Shortens serde/toml messages and adds a suggestion for a misspelt key.
pub fn tidy_toml_message(msg: &str) -> String {
    let msg = msg.trim().replace('`', "'");
    if let Some(rest) = msg.strip_prefix("unknown field '") {
        if let Some(end) = rest.find('\'') {
            let key = &rest[..end];
            let expected: Vec<&str> = rest[end..]
                .split('\'')
                .skip(2)
                .step_by(2)
                .filter(|s| !s.is_empty())
                .collect();
            let mut out = format!("unknown key '{key}'");
            if let Some(best) = did_you_mean(key, &expected) {
                out.push_str(&format!(", did you mean '{best}'?"));
            } else if !expected.is_empty() {
                out.push_str(&format!(" (expected one of: {})", expected.join(", ")));
            }
            return out;
        }
    }
    if let Some(rest) = msg.strip_prefix("missing field '") {
        if let Some(end) = rest.find('\'') {
            return format!("missing key '{}'", &rest[..end]);
        }
    }
    if msg.starts_with("invalid type")
        || msg.starts_with("invalid value")
        || msg.starts_with("duplicate field")
    {
        return msg;
    }
    format!("TOML syntax error: {msg}")
}

/// The candidate closest to `word` by edit distance, if it is close enough to be a typo.
pub fn did_you_mean<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Levenshtein distance.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// A TOML table kept in file order, with spanned keys.
#[derive(Debug)]
pub struct Ordered<V>(pub Vec<(toml::Spanned<String>, V)>);

impl<V> Default for Ordered<V> {
    fn default() -> Self {
        Ordered(Vec::new())
    }
}

impl<'de, V: serde::Deserialize<'de>> serde::Deserialize<'de> for Ordered<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V2<V>(std::marker::PhantomData<V>);
        impl<'de, V: serde::Deserialize<'de>> serde::de::Visitor<'de> for V2<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table, e.g. { c = 500 }")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some((k, val)) = m.next_entry()? {
                    v.push((k, val));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(V2(std::marker::PhantomData))
    }
}

/// "unknown output 'x' in model 'm', did you mean 'y'? (outputs: ...)"
pub fn unknown(what: &str, name: &str, known: &[String], model: &str) -> String {
    let refs: Vec<&str> = known.iter().map(|s| s.as_str()).collect();
    let in_model = if model.is_empty() {
        String::new()
    } else {
        format!(" in model '{model}'")
    };
    match did_you_mean(name, &refs) {
        Some(b) => format!("unknown {what} '{name}'{in_model}, did you mean '{b}'?"),
        None => format!(
            "unknown {what} '{name}'{in_model} (known: {})",
            refs.join(", ")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let s = Source {
            file: "f",
            text: "ab\ncdé\nx",
        };
        assert_eq!(s.line_col(0), (1, 1));
        assert_eq!(s.line_col(4), (2, 2));
        assert_eq!(s.line_col(s.text.len() - 1), (3, 1));
    }

    #[test]
    fn suggests_close_keys() {
        assert_eq!(did_you_mean("mas", &["id", "mass", "points"]), Some("mass"));
        assert_eq!(did_you_mean("zzzzzz", &["id", "mass"]), None);
        let m = tidy_toml_message("unknown field `mas`, expected one of `id`, `mass`");
        assert_eq!(m, "unknown key 'mas', did you mean 'mass'?");
    }
}
