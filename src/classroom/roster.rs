//! Who may log in: a TOML roster, one `[[student]]` per student (and `[[instructor]]` for the
//! instructors, who get the class's status instead of a lab):
//!
//! ```toml
//! [[student]]
//! id = "s1234"
//! name = "Ada Lovelace"
//! keys = ["ssh-ed25519 AAAAC3Nz... ada@laptop"]
//! ```
//!
//! A key is any OpenSSH public key line (Ed25519, ECDSA, RSA; the comment is ignored). A key
//! decides who someone is, so one key may belong to one person only, and an id only once.

use std::collections::HashMap;
use std::path::Path;

use russh::keys::ssh_key::public::KeyData;
use russh::keys::PublicKey;
use serde::Deserialize;

pub use super::error::{RosterError, RosterFileError};

/// What a person may do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Student,
    Instructor,
}

/// One person of the roster.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Person {
    pub id: String,
    pub name: String,
    pub role: Role,
}

/// The roster, by key.
#[derive(Debug, Clone, Default)]
pub struct Roster {
    by_key: HashMap<KeyData, usize>,
    pub people: Vec<Person>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default)]
    student: Vec<Entry>,
    #[serde(default)]
    instructor: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    id: String,
    #[serde(default)]
    name: String,
    keys: Vec<String>,
}

impl Roster {
    /// Reads and checks a roster file.
    pub fn load(path: &Path) -> Result<Roster, RosterFileError> {
        let text = crate::files::read_user_file(path).map_err(|source| RosterFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Roster::parse(&text).map_err(|source| RosterFileError::Invalid {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Parses a roster. Errors name the entry and key at fault.
    pub fn parse(text: &str) -> Result<Roster, RosterError> {
        let file: File = toml::from_str(text).map_err(|e| RosterError::Toml(Box::new(e)))?;
        let mut r = Roster::default();
        let entries = file
            .student
            .into_iter()
            .map(|e| (e, Role::Student))
            .chain(file.instructor.into_iter().map(|e| (e, Role::Instructor)));
        for (e, role) in entries {
            let id = e.id.trim().to_string();
            if id.is_empty() || id.len() > 64 || id.chars().any(|c| c.is_control()) {
                return Err(RosterError::BadId(e.id));
            }
            if r.people.iter().any(|p| p.id == id) {
                return Err(RosterError::IdTwice(id));
            }
            if e.keys.is_empty() {
                return Err(RosterError::NoKeys(id));
            }
            let at = r.people.len();
            for (n, line) in e.keys.iter().enumerate() {
                let key =
                    PublicKey::from_openssh(line.trim()).map_err(|source| RosterError::BadKey {
                        n: n + 1,
                        id: id.clone(),
                        source,
                    })?;
                if let Some(other) = r.by_key.insert(key.key_data().clone(), at) {
                    let who = r.people.get(other).map_or(id.as_str(), |p| p.id.as_str());
                    return Err(RosterError::SharedKey {
                        n: n + 1,
                        other: who.to_string(),
                        id,
                    });
                }
            }
            r.people.push(Person {
                id,
                name: e.name,
                role,
            });
        }
        Ok(r)
    }

    /// Who owns this key.
    pub fn who(&self, key: &PublicKey) -> Option<&Person> {
        self.by_key
            .get(key.key_data())
            .and_then(|&i| self.people.get(i))
    }

    pub fn students(&self) -> impl Iterator<Item = &Person> {
        self.people.iter().filter(|p| p.role == Role::Student)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // ssh-keygen -t ed25519 -N '' -f k  (a throwaway key made for this test)
    const ED: &str = "ssh-ed25519 AAAAC3NzaC1lZDI1NTE5AAAAIN81b0BMvEQ2iRa90B3LO113A0nSEcFLn8B7hrjmcUgj ada@laptop";

    #[test]
    fn parses_and_finds() {
        let r = Roster::parse(&format!(
            "[[student]]\nid = \"s1\"\nname = \"Ada\"\nkeys = [\"{ED}\"]\n"
        ))
        .expect("parses");
        let key = PublicKey::from_openssh(ED).expect("key");
        assert_eq!(r.who(&key).map(|p| p.id.as_str()), Some("s1"));
    }

    #[test]
    fn refuses_shared_keys_and_bad_lines() {
        let twice = format!(
            "[[student]]\nid = \"a\"\nkeys = [\"{ED}\"]\n[[student]]\nid = \"b\"\nkeys = [\"{ED}\"]\n"
        );
        let e = Roster::parse(&twice).expect_err("shared key").to_string();
        assert!(e.contains("also a key of 'a'"), "{e}");
        let bad = "[[student]]\nid = \"a\"\nkeys = [\"ssh-ed25519 nonsense\"]\n";
        let e = Roster::parse(bad).expect_err("bad key").to_string();
        assert!(e.contains("key 1 of 'a'"), "{e}");
    }
}
