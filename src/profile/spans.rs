//! Where things are in a profile's TOML text, so that a message about a bad
//! profile can name the line and the field: the key path at a byte offset
//! (for the errors serde reports with a span) and the line of a key path (for
//! the checks made after parsing, which only know the field).

use std::fmt;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Key {
    Field(String),
    Index(usize),
}

/// A key path such as `papers[1].x_range`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Key>);

impl KeyPath {
    /// The path one step further down.
    pub fn field(&self, name: &str) -> Self {
        self.then(Key::Field(name.into()))
    }

    /// The path to element `i` of this array.
    pub fn index(&self, i: usize) -> Self {
        self.then(Key::Index(i))
    }

    fn then(&self, key: Key) -> Self {
        let mut keys = self.0.clone();
        keys.push(key);
        Self(keys)
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, key) in self.0.iter().enumerate() {
            match key {
                Key::Field(name) if i == 0 => write!(f, "{name}")?,
                Key::Field(name) => write!(f, ".{name}")?,
                Key::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// The 1-based line holding byte `offset` of `text`.
pub fn line_number(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The deepest key path whose key or value covers byte `offset`, or `None`
/// when the text is not valid TOML or the offset lies outside every key.
///
/// Children are searched before their parent because an `[[array]]`
/// element's own span covers only its header line, while its keys follow.
pub fn path_at(text: &str, offset: usize) -> Option<KeyPath> {
    let root = parse(text)?;
    let mut keys = deepest(&root, offset)?;
    keys.reverse();
    Some(KeyPath(keys))
}

/// The 1-based line of the key (or, for an array element, the value) at
/// `path`, or `None` when the text is not valid TOML or has no such path.
pub fn line_of(text: &str, path: &KeyPath) -> Option<usize> {
    let root = parse(text)?;
    let mut value = &root;
    let mut start = root.span().start;
    for key in &path.0 {
        let child = match key {
            Key::Field(name) => {
                let table = value.get_ref().as_table()?;
                let (k, v) = table.iter().find(|(k, _)| k.get_ref() == name)?;
                start = k.span().start;
                v
            }
            Key::Index(i) => {
                let v = value.get_ref().get(*i)?;
                start = v.span().start;
                v
            }
        };
        value = child;
    }
    Some(line_number(text, start))
}

fn parse(text: &str) -> Option<Spanned<DeValue<'_>>> {
    let table = DeTable::parse(text).ok()?;
    let span = table.span();
    Some(Spanned::new(span, DeValue::Table(table.into_inner())))
}

/// The keys from `offset`'s deepest covering node up to `value`, innermost
/// first.
fn deepest(value: &Spanned<DeValue<'_>>, offset: usize) -> Option<Vec<Key>> {
    match value.get_ref() {
        DeValue::Table(table) => {
            for (k, v) in table.iter() {
                if let Some(mut keys) = deepest(v, offset) {
                    keys.push(Key::Field(k.get_ref().to_string()));
                    return Some(keys);
                }
                if k.span().contains(&offset) {
                    return Some(vec![Key::Field(k.get_ref().to_string())]);
                }
            }
        }
        DeValue::Array(array) => {
            for (i, v) in array.iter().enumerate() {
                if let Some(mut keys) = deepest(v, offset) {
                    keys.push(Key::Index(i));
                    return Some(keys);
                }
            }
        }
        _ => {}
    }
    value.span().contains(&offset).then(Vec::new)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n\n[velocity]\nmm_s = 3\n\n[[papers]]\nname = \"a4\"\nx_range = [0, 1]\n\n[[papers]]\nname = \"a3\"\nx_range = [0, 2]\n";

    fn path(keys: &[Key]) -> KeyPath {
        KeyPath(keys.to_vec())
    }

    fn field(name: &str) -> Key {
        Key::Field(name.into())
    }

    #[test]
    fn paths_print_like_toml_keys() {
        let p = KeyPath::default().field("papers").index(1).field("x_range");
        assert_eq!(p.to_string(), "papers[1].x_range");
    }

    #[test]
    fn finds_the_path_at_an_offset() {
        let range = TEXT.find("[0, 2]").unwrap();
        assert_eq!(
            path_at(TEXT, range),
            Some(path(&[field("papers"), Key::Index(1), field("x_range")]))
        );
        assert_eq!(
            path_at(TEXT, range + 4),
            Some(path(&[
                field("papers"),
                Key::Index(1),
                field("x_range"),
                Key::Index(1)
            ]))
        );
        let header = TEXT.rfind("[[papers]]").unwrap() + 2;
        assert_eq!(
            path_at(TEXT, header),
            Some(path(&[field("papers"), Key::Index(1)]))
        );
        assert_eq!(
            path_at(TEXT, TEXT.find("mm_s").unwrap()),
            Some(path(&[field("velocity"), field("mm_s")]))
        );
        assert_eq!(path_at("name = ", 3), None, "invalid TOML has no paths");
    }

    #[test]
    fn finds_the_line_of_a_path() {
        let second_range = path(&[field("papers"), Key::Index(1), field("x_range")]);
        assert_eq!(line_of(TEXT, &second_range), Some(12));
        assert_eq!(line_of(TEXT, &path(&[field("velocity")])), Some(3));
        assert_eq!(line_of(TEXT, &path(&[field("missing")])), None);
        assert_eq!(line_number(TEXT, 0), 1);
        assert_eq!(line_number(TEXT, TEXT.len() + 10), 13);
    }
}
