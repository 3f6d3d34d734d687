//! Locating problems in a TOML file, for both readers ([`super::config`] and
//! [`super::scenario`]): the key path (`struts[3].q`, `initial.rate_deg_s[2]`), the
//! value as written, the 1-based line and column (in characters) and the reason.
//!
//! A reader parses its text once into a [`Document`] (the spans of every key and
//! value). Then:
//! - a syntax error ([`Document::parse`]) or a schema error of serde
//!   ([`Document::deserialize`]: unknown, missing or wrongly typed key) becomes a
//!   [`TomlProblem`], located by the error's span: the deepest node whose span is
//!   the error's, or else contains its start. A missing key is reported at the path it
//!   should have, with the value `<missing>`;
//! - a value that parsed but is refused is placed with [`Document::locate`] (line,
//!   column and text of the node at a key path), or later, once the document is gone,
//!   from the [`Places`] it left ([`Document::places`]).
//!
//! Entries of arrays of tables that carry an `id` key (the configuration's
//! `[[struts]]` and `[[cmgs]]`) are named by that id as well ([`Entry`]), since the
//! file's order is not the order a reader thinks in.

use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;

use serde::de::DeserializeOwned;
use toml::de::{DeTable, DeValue};

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// A 0-based array index.
    Index(usize),
}

/// The key segment `k`.
pub fn key(k: &str) -> Seg {
    Seg::Key(k.to_owned())
}

fn bare_key(k: &str) -> bool {
    !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// A key path as TOML writes it: `a.b[2].c`, quoting keys that are not bare.
pub fn format_path(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                if bare_key(k) {
                    s.push_str(k);
                } else {
                    s.push_str(&format!("{k:?}"));
                }
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Text of a value for a message: short values verbatim on one line, tables as
/// `<table>`, anything longer than 120 characters cut with `...`.
fn value_text(text: &str, v: &toml::Spanned<DeValue<'_>>) -> Option<String> {
    if v.get_ref().is_table() {
        return Some("<table>".to_owned());
    }
    let raw = text.get(v.span())?;
    let one_line = raw.split_whitespace().collect::<Vec<_>>().join(" ");
    const MAX: usize = 120;
    if one_line.chars().count() > MAX {
        let cut: String = one_line.chars().take(MAX).collect();
        Some(format!("{cut}..."))
    } else {
        Some(one_line)
    }
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before.get(start..).map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

/// Key name of a serde "missing field `name`" message.
fn missing_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("missing field `")?;
    rest.split('`').next()
}

/// A node of the parsed document an error points at.
struct Hit {
    path: Vec<Seg>,
    /// Text of the node's value.
    value: Option<String>,
}

type SpanPred<'p> = &'p dyn Fn(&Range<usize>) -> bool;

/// The deepest node whose key or value span satisfies `pred` (tables of arrays of
/// tables have the span of their header, so every child is searched first).
fn find<'a>(table: &'a DeTable<'a>, text: &str, pred: SpanPred<'_>, path: &mut Vec<Seg>) -> Option<Hit> {
    for (k, v) in table.iter() {
        path.push(Seg::Key(k.get_ref().to_string()));
        if let Some(hit) = find_value(v, text, pred, path) {
            return Some(hit);
        }
        if pred(&k.span()) {
            return Some(Hit { path: path.clone(), value: value_text(text, v) });
        }
        path.pop();
    }
    None
}

fn find_value<'a>(v: &'a toml::Spanned<DeValue<'a>>, text: &str, pred: SpanPred<'_>, path: &mut Vec<Seg>) -> Option<Hit> {
    match v.get_ref() {
        DeValue::Table(t) => {
            if let Some(hit) = find(t, text, pred, path) {
                return Some(hit);
            }
        }
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                if let Some(hit) = find_value(e, text, pred, path) {
                    return Some(hit);
                }
                path.pop();
            }
        }
        _ => {}
    }
    if pred(&v.span()) {
        return Some(Hit { path: path.clone(), value: value_text(text, v) });
    }
    None
}

/// An entry of an array of tables (`[[struts]]` or `[[cmgs]]`) an error is in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The array: `struts` or `cmgs`.
    pub table: String,
    /// Position in the file, 0-based (the index of the key path `struts[3].q`).
    pub index: usize,
    /// The entry's `id`, if it has a readable one.
    pub id: Option<i64>,
}

impl fmt::Display for Entry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.id {
            Some(id) => write!(f, "in the [[{}]] entry with id = {} (index {} counting from 0)", self.table, id, self.index),
            None => write!(f, "in the [[{}]] entry at index {} counting from 0 (it has no valid id)", self.table, self.index),
        }
    }
}

/// A file the TOML parser or the schema (serde) refused, located in the file.
#[derive(Debug, Clone)]
pub struct TomlProblem {
    /// The file (or other origin) of the text.
    pub origin: String,
    /// Key path of the offending item, e.g. `bus.mass`, `struts[3].q`; for a
    /// missing key, the path it should have. `None` if it cannot be located.
    pub key: Option<String>,
    /// The offending value as written in the file (`<missing>` for a missing key),
    /// `None` if it cannot be located.
    pub value: Option<String>,
    /// The `[[struts]]` / `[[cmgs]]` entry the key is in, if any.
    pub entry: Option<Entry>,
    /// 1-based line of the offending item, if known.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the offending item, if known.
    pub column: Option<usize>,
    /// The reason: toml's or serde's message (names unknown or missing keys).
    pub message: String,
    /// toml's full report: line, column, the source line and the message.
    pub report: String,
}

impl fmt::Display for TomlProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.origin)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, " line {l}, column {c}:")?;
        }
        match (&self.key, &self.value) {
            (Some(k), Some(v)) => write!(f, " {k} = {v}:")?,
            (Some(k), None) => write!(f, " {k}:")?,
            (None, Some(v)) => write!(f, " {v}:")?,
            (None, None) => {}
        }
        write!(f, " {}", self.message)?;
        if let Some(e) = &self.entry {
            write!(f, "; {e}")?;
        }
        write!(f, "\n{}", self.report.trim_end())
    }
}

/// Where a value is written: its 1-based line and column and its text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Place {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// The value as written (one line, long values cut).
    pub text: String,
}

/// The [`Place`] of every value of a file, by key path (`step`,
/// `failures[1].strut`, `initial.rate_deg_s[2]`), and the file's name: what a check
/// after reading needs to report a located error.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Places {
    /// The file (or other origin) of the text.
    pub origin: String,
    by_key: BTreeMap<String, Place>,
}

impl Places {
    /// The place of the value at key path `key`, if the file has it.
    pub fn get(&self, key: &str) -> Option<&Place> {
        self.by_key.get(key)
    }
}

/// A parsed TOML text: the spans of its keys and values, for placing errors.
pub struct Document<'t> {
    origin: String,
    text: &'t str,
    root: DeTable<'t>,
    /// Arrays of tables whose entries are named by their `id` key.
    id_tables: &'static [&'static str],
}

impl<'t> Document<'t> {
    /// Parses `text`, which messages call `origin`; the entries of the arrays of
    /// tables `id_tables` are named by their `id` in problems. A syntax error comes
    /// back located in the part of the text that parsed.
    pub fn parse(origin: &str, text: &'t str, id_tables: &'static [&'static str]) -> Result<Self, Box<TomlProblem>> {
        match DeTable::parse(text) {
            Ok(doc) => Ok(Self { origin: origin.to_owned(), text, root: doc.into_inner(), id_tables }),
            Err(e) => {
                let (partial, _) = DeTable::parse_recoverable(text);
                let doc = Self { origin: origin.to_owned(), text, root: partial.into_inner(), id_tables };
                Err(Box::new(doc.problem(&e)))
            }
        }
    }

    /// The file's name in messages.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The text as the file schema `T`; a schema error (unknown, missing, wrongly typed
    /// key) comes back located.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, Box<TomlProblem>> {
        toml::from_str(self.text).map_err(|e| Box::new(self.problem(&e)))
    }

    /// The node at `path`: its place in the file, or `None` if the file does not have it.
    pub fn locate(&self, path: &[Seg]) -> Option<Place> {
        let (Seg::Key(first), rest) = path.split_first()? else {
            return None;
        };
        let mut node = self.root.get(first.as_str())?;
        for seg in rest {
            node = match seg {
                Seg::Key(k) => node.get_ref().get(k.as_str())?,
                Seg::Index(i) => node.get_ref().get(*i)?,
            };
        }
        self.place(node)
    }

    /// The place of every value (tables excepted), by key path.
    pub fn places(&self) -> Places {
        let mut places = Places { origin: self.origin.clone(), by_key: BTreeMap::new() };
        let mut path = Vec::new();
        for (k, v) in self.root.iter() {
            path.push(Seg::Key(k.get_ref().to_string()));
            self.collect(v, &mut path, &mut places.by_key);
            path.pop();
        }
        places
    }

    fn place(&self, node: &toml::Spanned<DeValue<'_>>) -> Option<Place> {
        let (line, column) = line_column(self.text, node.span().start);
        Some(Place { line, column, text: value_text(self.text, node)? })
    }

    fn collect(&self, v: &toml::Spanned<DeValue<'_>>, path: &mut Vec<Seg>, out: &mut BTreeMap<String, Place>) {
        match v.get_ref() {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    path.push(Seg::Key(k.get_ref().to_string()));
                    self.collect(v, path, out);
                    path.pop();
                }
                return;
            }
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    path.push(Seg::Index(i));
                    self.collect(e, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
        if let Some(p) = self.place(v) {
            out.insert(format_path(path), p);
        }
    }

    /// The entry of an id table a path is in, with its id read from the document.
    fn entry_of(&self, path: &[Seg]) -> Option<Entry> {
        let (Some(Seg::Key(table)), Some(Seg::Index(index))) = (path.first(), path.get(1)) else {
            return None;
        };
        if !self.id_tables.contains(&table.as_str()) {
            return None;
        }
        let id = self
            .root
            .get(table.as_str())
            .and_then(|a| a.get_ref().get(*index))
            .and_then(|e| e.get_ref().get("id"))
            .and_then(|id| id.get_ref().as_integer())
            .and_then(|i| i64::from_str_radix(i.as_str(), i.radix()).ok());
        Some(Entry { table: table.clone(), index: *index, id })
    }

    /// Locates a toml/serde error in the document.
    fn problem(&self, e: &toml::de::Error) -> TomlProblem {
        let mut problem = TomlProblem {
            origin: self.origin.clone(),
            key: None,
            value: None,
            entry: None,
            line: None,
            column: None,
            message: e.message().to_owned(),
            report: e.to_string(),
        };
        let Some(span) = e.span() else {
            return problem;
        };
        let missing = missing_field(&problem.message).map(str::to_owned);
        // serde reports a key missing from the root with an empty span at the start,
        // which is no position in the file.
        let root_missing = span.is_empty() && missing.is_some();
        if !root_missing {
            let (line, column) = line_column(self.text, span.start);
            problem.line = Some(line);
            problem.column = Some(column);
        }
        let hit = if root_missing {
            Some(Hit { path: Vec::new(), value: None })
        } else {
            let exact = |r: &Range<usize>| *r == span;
            let within = |r: &Range<usize>| r.contains(&span.start);
            find(&self.root, self.text, &exact, &mut Vec::new()).or_else(|| find(&self.root, self.text, &within, &mut Vec::new()))
        };
        if let Some(mut hit) = hit {
            problem.entry = self.entry_of(&hit.path);
            if let Some(name) = missing {
                hit.path.push(Seg::Key(name));
                hit.value = Some("<missing>".to_owned());
            }
            problem.key = Some(format_path(&hit.path)).filter(|k| !k.is_empty());
            problem.value = hit.value;
        }
        problem
    }
}
