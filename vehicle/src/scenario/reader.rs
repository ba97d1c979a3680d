//! A span-aware reader over a parsed TOML document that collects every
//! problem at once (for `railkec check`) instead of stopping at the first.
//!
//! Each problem names the file, the line and column, the dotted field path,
//! what was found and what was expected. Unknown keys are reported with the
//! nearest valid name.

use std::cell::RefCell;
use std::fmt;
use std::path::{Path, PathBuf};

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One problem found in a scenario file.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// The scenario file.
    pub file: PathBuf,
    /// 1-based line of the offending value or key (0 if unknown).
    pub line: usize,
    /// 1-based column (0 if unknown).
    pub column: usize,
    /// Dotted path of the field, e.g. `wheelset[1].mass_kg`.
    pub field: String,
    /// What was found and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(
                f,
                "{}:{}:{}: {}: {}",
                self.file.display(),
                self.line,
                self.column,
                self.field,
                self.message
            )
        } else {
            write!(
                f,
                "{}: {}: {}",
                self.file.display(),
                self.field,
                self.message
            )
        }
    }
}

/// A parsed document plus the sink of its diagnostics.
pub struct Document<'i> {
    file: PathBuf,
    source: &'i str,
    root: Spanned<DeTable<'i>>,
    diagnostics: RefCell<Vec<Diagnostic>>,
}

impl<'i> Document<'i> {
    /// Parses `source` (the text of `file`). A TOML syntax error is returned
    /// as diagnostics (with best-effort recovery, so several may be listed).
    pub fn parse(file: &Path, source: &'i str) -> Result<Self, Vec<Diagnostic>> {
        Self::parse_with(file, source, &[])
    }

    /// As [`Self::parse`], then applies `overrides` (in order) to the
    /// document before anything is read, so that the overridden values are
    /// validated like the file's own. A bad override path or value is a
    /// diagnostic naming the override.
    pub fn parse_with(
        file: &Path,
        source: &'i str,
        overrides: &'i [Override],
    ) -> Result<Self, Vec<Diagnostic>> {
        let (mut root, errors) = DeTable::parse_recoverable(source);
        if !errors.is_empty() {
            return Err(errors
                .into_iter()
                .map(|e| {
                    let (line, column) = e
                        .span()
                        .map(|s| line_col(source, s.start))
                        .unwrap_or((0, 0));
                    Diagnostic {
                        file: file.to_path_buf(),
                        line,
                        column,
                        field: "(syntax)".to_string(),
                        message: e.message().to_string(),
                    }
                })
                .collect());
        }
        let problems: Vec<Diagnostic> = overrides
            .iter()
            .filter_map(|o| {
                o.apply(root.get_mut()).err().map(|message| Diagnostic {
                    file: file.to_path_buf(),
                    line: 0,
                    column: 0,
                    field: format!("override {}", o.path),
                    message,
                })
            })
            .collect();
        if !problems.is_empty() {
            return Err(problems);
        }
        Ok(Self {
            file: file.to_path_buf(),
            source,
            root,
            diagnostics: RefCell::new(Vec::new()),
        })
    }

    /// The root table.
    pub fn root(&self) -> Table<'_, 'i> {
        Table {
            doc: self,
            path: String::new(),
            table: self.root.get_ref(),
            span: self.root.span(),
            used: RefCell::new(Vec::new()),
        }
    }

    /// Records a problem at a byte span.
    pub fn report(&self, span: std::ops::Range<usize>, field: &str, message: impl Into<String>) {
        let (line, column) = line_col(self.source, span.start);
        self.diagnostics.borrow_mut().push(Diagnostic {
            file: self.file.clone(),
            line,
            column,
            field: field.to_string(),
            message: message.into(),
        });
    }

    /// All problems recorded so far, in file order.
    pub fn into_diagnostics(self) -> Vec<Diagnostic> {
        let mut d = self.diagnostics.into_inner();
        d.sort_by_key(|x| (x.line, x.column));
        d
    }

    /// Whether any problem was recorded.
    pub fn has_errors(&self) -> bool {
        !self.diagnostics.borrow().is_empty()
    }

    /// The file the document came from.
    pub fn file(&self) -> &Path {
        &self.file
    }
}

/// A change of one scenario value by field path, applied to the document
/// before it is read (command-line options, sweeps).
///
/// The path is dotted, with `[i]` for the i-th table of an array of tables
/// or `[name]` for the one whose `name` is `name`: `motion.speed_m_s`,
/// `track.segment[2].radius_m`, `body[front_wheelset].y_mm`,
/// `contact.method`. The value is TOML text: `12.5`, `"elastic-1"`, `true`.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted field path.
    pub path: String,
    /// The new value as TOML text.
    pub value: String,
}

impl Override {
    /// An override of `path` with the TOML value text `value`.
    pub fn new(path: impl Into<String>, value: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            value: value.into(),
        }
    }

    /// Parses `path=value`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (p, v) = text
            .split_once('=')
            .ok_or_else(|| format!("\"{text}\": expected PATH=VALUE, e.g. motion.speed_m_s=15"))?;
        Ok(Self::new(p.trim(), v.trim()))
    }

    fn apply<'i>(&'i self, root: &mut DeTable<'i>) -> Result<(), String> {
        let value = DeValue::parse(&self.value).map_err(|e| {
            format!(
                "value `{}` is not a TOML value ({}); strings need quotes, e.g. \"elastic-1\"",
                self.value,
                e.message()
            )
        })?;
        let value = value.into_inner();
        let segments: Vec<&str> = self.path.split('.').collect();
        if segments.iter().any(|s| s.is_empty()) {
            return Err("empty path segment".into());
        }
        let mut table: &mut DeTable<'i> = root;
        for (k, seg) in segments.iter().enumerate() {
            let (key, index) = match seg.split_once('[') {
                Some((key, rest)) => {
                    let idx = rest.strip_suffix(']').ok_or_else(|| {
                        format!("segment `{seg}`: expected KEY[INDEX] or KEY[NAME]")
                    })?;
                    (key, Some(idx))
                }
                None => (*seg, None),
            };
            let last = k + 1 == segments.len();
            if last && index.is_none() {
                let span = table
                    .iter()
                    .find(|(kk, _)| kk.get_ref().as_ref() == key)
                    .map_or(0..0, |(_, v)| v.span());
                let existing = table
                    .keys()
                    .find(|kk| kk.get_ref().as_ref() == key)
                    .cloned();
                let entry_key =
                    existing.unwrap_or_else(|| Spanned::new(span.clone(), key.to_string().into()));
                table.insert(entry_key, Spanned::new(span, value));
                return Ok(());
            }
            // A table the file leaves out (its fields take their defaults)
            // is created; a list of tables must exist to be indexed.
            if index.is_none() && !table.keys().any(|kk| kk.get_ref().as_ref() == key) {
                table.insert(
                    Spanned::new(0..0, key.to_string().into()),
                    Spanned::new(0..0, DeValue::Table(DeTable::new())),
                );
            }
            let entry = table
                .iter_mut()
                .find(|(kk, _)| kk.get_ref().as_ref() == key)
                .map(|(_, v)| v)
                .ok_or_else(|| format!("no list `{key}` in the file to index"))?;
            let next = match (entry.get_mut(), index) {
                (DeValue::Table(t), None) => t,
                (DeValue::Array(a), Some(idx)) => {
                    let n = a.len();
                    let found = match idx.parse::<usize>() {
                        Ok(i) => a.get_mut(i).ok_or_else(|| {
                            format!("`{key}` has {n} entries; index {idx} is out of range")
                        })?,
                        Err(_) => a
                            .iter_mut()
                            .find(|v| match v.get_ref() {
                                DeValue::Table(t) => t.iter().any(|(kk, vv)| {
                                    kk.get_ref().as_ref() == "name"
                                        && matches!(vv.get_ref(), DeValue::String(s) if s.as_ref() == idx)
                                }),
                                _ => false,
                            })
                            .ok_or_else(|| format!("no `{key}` entry named \"{idx}\""))?,
                    };
                    match found.get_mut() {
                        DeValue::Table(t) => t,
                        _ => return Err(format!("`{key}[{idx}]` is not a table")),
                    }
                }
                (DeValue::Array(_), None) => {
                    return Err(format!(
                        "`{key}` is a list of tables: say which, `{key}[0]` or `{key}[NAME]`"
                    ));
                }
                (_, _) => return Err(format!("`{seg}` is not a table or a list of tables")),
            };
            table = next;
            if last {
                return Err("the path ends at a table; name a field".into());
            }
        }
        Ok(())
    }
}

fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate nearest to `word`, if reasonably near.
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// A view of one TOML table that records which keys were read, so that
/// [`Table::finish`] can report unknown keys.
pub struct Table<'d, 'i> {
    doc: &'d Document<'i>,
    path: String,
    table: &'d DeTable<'i>,
    span: std::ops::Range<usize>,
    used: RefCell<Vec<&'static str>>,
}

/// A numeric constraint checked by the typed getters.
#[derive(Debug, Clone, Copy)]
pub enum Range {
    /// Any finite number.
    Any,
    /// Strictly positive.
    Positive,
    /// Zero or positive.
    NonNegative,
    /// Inside [lo, hi].
    Within(f64, f64),
    /// Inside (0, hi].
    PositiveAtMost(f64),
}

impl Range {
    fn check(self, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("found {v}, expected a finite number"));
        }
        match self {
            Range::Any => Ok(()),
            Range::Positive if v > 0.0 => Ok(()),
            Range::Positive => Err(format!("found {v}, expected a value > 0")),
            Range::NonNegative if v >= 0.0 => Ok(()),
            Range::NonNegative => Err(format!("found {v}, expected a value >= 0")),
            Range::Within(lo, hi) if (lo..=hi).contains(&v) => Ok(()),
            Range::Within(lo, hi) => Err(format!("found {v}, expected a value in [{lo}, {hi}]")),
            Range::PositiveAtMost(hi) if v > 0.0 && v <= hi => Ok(()),
            Range::PositiveAtMost(hi) => Err(format!("found {v}, expected a value in (0, {hi}]")),
        }
    }
}

impl<'d, 'i> Table<'d, 'i> {
    fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn lookup(&self, key: &'static str) -> Option<&'d Spanned<DeValue<'i>>> {
        self.used.borrow_mut().push(key);
        self.table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map(|(_, v)| v)
    }

    /// Reports the value `v` of `key` as not of the kind expected: "found
    /// <what it is>, expected <expected>".
    fn wrong_kind(&self, key: &str, v: &Spanned<DeValue<'i>>, expected: &str) {
        self.wrong_kind_at(&self.field(key), v, expected);
    }

    /// As [`Self::wrong_kind`] for the value `v` at the field path `field`
    /// (an item of an array).
    fn wrong_kind_at(&self, field: &str, v: &Spanned<DeValue<'i>>, expected: &str) {
        self.doc.report(
            v.span(),
            field,
            format!("found {}, expected {expected}", describe(v.get_ref())),
        );
    }

    /// Reports the required `key` as absent: "missing; expected <what>".
    fn missing(&self, key: &str, what: &str) {
        self.doc.report(
            self.span.clone(),
            &self.field(key),
            format!("missing; expected {what}"),
        );
    }

    /// Dotted path of this table.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Records a problem on this table's key `key` (or on the table itself).
    pub fn report(&self, key: &str, message: impl Into<String>) {
        let span = self
            .table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key)
            .map_or(self.span.clone(), |(_, v)| v.span());
        self.doc.report(span, &self.field(key), message);
    }

    /// Whether `key` is present (marks it as known).
    pub fn has(&self, key: &'static str) -> bool {
        self.lookup(key).is_some()
    }

    fn number(&self, key: &'static str, v: &Spanned<DeValue<'i>>) -> Option<f64> {
        let parsed = match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix())
                .ok()
                .map(|x| x as f64),
            DeValue::Float(f) => f.as_str().replace('_', "").parse::<f64>().ok(),
            _ => None,
        };
        if parsed.is_none() {
            self.wrong_kind(key, v, "a number");
        }
        parsed
    }

    /// An optional number checked against `range`; `default` when absent.
    pub fn f64_or(&self, key: &'static str, default: f64, range: Range) -> f64 {
        match self.lookup(key) {
            None => default,
            Some(v) => match self.number(key, v) {
                Some(x) => {
                    if let Err(m) = range.check(x) {
                        self.doc.report(v.span(), &self.field(key), m);
                    }
                    x
                }
                None => default,
            },
        }
    }

    /// A required number checked against `range`. Missing or invalid values
    /// are reported and give NaN (the caller never runs with them, because
    /// the document then has errors).
    pub fn f64_req(&self, key: &'static str, what: &str, range: Range) -> f64 {
        match self.lookup(key) {
            None => {
                self.missing(key, what);
                f64::NAN
            }
            Some(_) => self.f64_or(key, f64::NAN, range),
        }
    }

    /// An optional number; `None` when absent.
    pub fn f64_opt(&self, key: &'static str, range: Range) -> Option<f64> {
        if self.lookup(key).is_some() {
            Some(self.f64_or(key, f64::NAN, range))
        } else {
            None
        }
    }

    /// An optional non-negative integer.
    pub fn usize_or(&self, key: &'static str, default: usize, lo: usize, hi: usize) -> usize {
        match self.lookup(key) {
            None => default,
            Some(v) => match v.get_ref() {
                DeValue::Integer(i) => {
                    match i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()) {
                        Ok(x) if x >= lo as i64 && x <= hi as i64 => x as usize,
                        _ => {
                            self.doc.report(
                                v.span(),
                                &self.field(key),
                                format!(
                                    "found {}, expected an integer in [{lo}, {hi}]",
                                    i.as_str()
                                ),
                            );
                            default
                        }
                    }
                }
                _ => {
                    self.wrong_kind(key, v, "an integer");
                    default
                }
            },
        }
    }

    /// An optional boolean.
    pub fn bool_or(&self, key: &'static str, default: bool) -> bool {
        match self.lookup(key) {
            None => default,
            Some(v) => match v.get_ref() {
                DeValue::Boolean(b) => *b,
                _ => {
                    self.wrong_kind(key, v, "true or false");
                    default
                }
            },
        }
    }

    /// An optional string.
    pub fn str_opt(&self, key: &'static str) -> Option<String> {
        let v = self.lookup(key)?;
        match v.get_ref() {
            DeValue::String(s) => Some(s.to_string()),
            _ => {
                self.wrong_kind(key, v, "a string");
                None
            }
        }
    }

    /// A required string.
    pub fn str_req(&self, key: &'static str, what: &str) -> String {
        if self.lookup(key).is_none() {
            self.missing(key, what);
            return String::new();
        }
        self.str_opt(key).unwrap_or_default()
    }

    /// An optional string restricted to `choices`; `default` when absent.
    pub fn choice_or(&self, key: &'static str, default: &str, choices: &[&str]) -> String {
        match self.str_opt(key) {
            None => default.to_string(),
            Some(s) if choices.contains(&s.as_str()) => s,
            Some(s) => {
                let hint = nearest(&s, choices)
                    .map(|n| format!(" (did you mean \"{n}\"?)"))
                    .unwrap_or_default();
                self.report(
                    key,
                    format!(
                        "found \"{s}\", expected one of {}{hint}",
                        choices
                            .iter()
                            .map(|c| format!("\"{c}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                );
                default.to_string()
            }
        }
    }

    /// An optional array of `N` numbers, each checked against `range`.
    pub fn vec_or<const N: usize>(
        &self,
        key: &'static str,
        default: [f64; N],
        range: Range,
    ) -> [f64; N] {
        let Some(v) = self.lookup(key) else {
            return default;
        };
        let DeValue::Array(items) = v.get_ref() else {
            self.wrong_kind(key, v, &format!("an array of {N} numbers"));
            return default;
        };
        if items.len() != N {
            self.doc.report(
                v.span(),
                &self.field(key),
                format!("found {} values, expected {N}", items.len()),
            );
            return default;
        }
        let mut out = default;
        for (o, item) in out.iter_mut().zip(items.iter()) {
            if let Some(x) = self.number(key, item) {
                if let Err(m) = range.check(x) {
                    self.doc.report(item.span(), &self.field(key), m);
                }
                *o = x;
            }
        }
        out
    }

    /// A required array of `N` numbers.
    pub fn vec_req<const N: usize>(&self, key: &'static str, what: &str, range: Range) -> [f64; N] {
        if self.lookup(key).is_none() {
            self.missing(key, what);
            return [f64::NAN; N];
        }
        self.vec_or(key, [f64::NAN; N], range)
    }

    /// An optional unit direction: `"x"`, `"y"`, `"z"` (optionally signed,
    /// `"-y"`) or an array of 3 numbers whose norm is 1 within 1e-6 (not
    /// normalised silently: a direction that is not a unit vector is
    /// usually a typing error). `default` when absent.
    pub fn direction_or(&self, key: &'static str, default: [f64; 3]) -> [f64; 3] {
        let Some(v) = self.lookup(key) else {
            return default;
        };
        match v.get_ref() {
            DeValue::String(s) => {
                let (sign, name) = match s.strip_prefix('-') {
                    Some(r) => (-1.0, r),
                    None => (1.0, s.strip_prefix('+').unwrap_or(s)),
                };
                match name {
                    "x" => [sign, 0.0, 0.0],
                    "y" => [0.0, sign, 0.0],
                    "z" => [0.0, 0.0, sign],
                    _ => {
                        self.doc.report(
                            v.span(),
                            &self.field(key),
                            format!("found \"{s}\", expected \"x\", \"y\", \"z\" (optionally signed) or a unit vector [x, y, z]"),
                        );
                        default
                    }
                }
            }
            DeValue::Array(_) => {
                let d = self.vec_or(key, [f64::NAN; 3], Range::Any);
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                if d.iter().all(|x| x.is_finite()) && (n - 1.0).abs() > 1e-6 {
                    self.doc.report(
                        v.span(),
                        &self.field(key),
                        format!(
                            "{d:?} is not a unit direction (norm {n}); give a vector of length 1"
                        ),
                    );
                }
                d
            }
            _ => {
                self.wrong_kind(key, v, "\"x\", \"y\", \"z\" or a unit vector [x, y, z]");
                default
            }
        }
    }

    /// A required array of `[a, b]` number pairs (a table), each number
    /// checked against `range`.
    pub fn pairs_req(&self, key: &'static str, what: &str, range: Range) -> Vec<[f64; 2]> {
        let Some(v) = self.lookup(key) else {
            self.missing(key, what);
            return Vec::new();
        };
        let DeValue::Array(items) = v.get_ref() else {
            self.wrong_kind(key, v, what);
            return Vec::new();
        };
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let field = format!("{}[{}]", self.field(key), i + 1);
            let DeValue::Array(pair) = item.get_ref() else {
                self.wrong_kind_at(&field, item, "a pair [a, b]");
                continue;
            };
            if pair.len() != 2 {
                self.doc.report(
                    item.span(),
                    &field,
                    format!("found {} values, expected a pair [a, b]", pair.len()),
                );
                continue;
            }
            let mut p = [f64::NAN; 2];
            for (o, x) in p.iter_mut().zip(pair.iter()) {
                if let Some(n) = self.number(key, x) {
                    if let Err(m) = range.check(n) {
                        self.doc.report(x.span(), &field, m);
                    }
                    *o = n;
                }
            }
            out.push(p);
        }
        out
    }

    /// An optional sub-table.
    pub fn table_opt(&self, key: &'static str) -> Option<Table<'d, 'i>> {
        let v = self.lookup(key)?;
        match v.get_ref() {
            DeValue::Table(t) => Some(Table {
                doc: self.doc,
                path: self.field(key),
                table: t,
                span: v.span(),
                used: RefCell::new(Vec::new()),
            }),
            _ => {
                self.wrong_kind(key, v, "a table");
                None
            }
        }
    }

    /// An optional array of tables (`[[key]]`); empty when absent.
    pub fn tables(&self, key: &'static str) -> Vec<Table<'d, 'i>> {
        let Some(v) = self.lookup(key) else {
            return Vec::new();
        };
        match v.get_ref() {
            DeValue::Array(items) => items
                .iter()
                .enumerate()
                .filter_map(|(i, item)| match item.get_ref() {
                    DeValue::Table(t) => Some(Table {
                        doc: self.doc,
                        path: format!("{}[{}]", self.field(key), i + 1),
                        table: t,
                        span: item.span(),
                        used: RefCell::new(Vec::new()),
                    }),
                    _ => {
                        self.wrong_kind_at(
                            &format!("{}[{}]", self.field(key), i + 1),
                            item,
                            "a table",
                        );
                        None
                    }
                })
                .collect(),
            _ => {
                self.wrong_kind(key, v, &format!("an array of tables ([[{key}]])"));
                Vec::new()
            }
        }
    }

    /// Reports every key of this table that was never read, with the
    /// nearest known name.
    pub fn finish(&self) {
        let used = self.used.borrow();
        for (k, _) in self.table.iter() {
            let name = k.get_ref().as_ref();
            if !used.contains(&name) {
                let hint = nearest(name, &used)
                    .map(|n| format!(" (did you mean \"{n}\"?)"))
                    .unwrap_or_else(|| {
                        if used.is_empty() {
                            String::new()
                        } else {
                            format!(" (known: {})", used.join(", "))
                        }
                    });
                self.doc
                    .report(k.span(), &self.field(name), format!("unknown field{hint}"));
            }
        }
    }
}

fn describe(v: &DeValue<'_>) -> String {
    match v {
        DeValue::String(s) => format!("the string \"{s}\""),
        DeValue::Integer(i) => format!("the integer {}", i.as_str()),
        DeValue::Float(f) => format!("the number {}", f.as_str()),
        DeValue::Boolean(b) => format!("the boolean {b}"),
        DeValue::Datetime(d) => format!("the date {d}"),
        DeValue::Array(_) => "an array".to_string(),
        DeValue::Table(_) => "a table".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diags(src: &str, read: impl Fn(&Table<'_, '_>)) -> Vec<Diagnostic> {
        let doc = Document::parse(Path::new("t.toml"), src).expect("parses");
        {
            let root = doc.root();
            read(&root);
            root.finish();
        }
        doc.into_diagnostics()
    }

    #[test]
    fn edit_distance_and_nearest() {
        assert_eq!(edit_distance("mass_kg", "mass_kg"), 0);
        assert_eq!(edit_distance("mas_kg", "mass_kg"), 1);
        assert_eq!(
            nearest("mas_kg", &["mass_kg", "inertia_kg_m2"]),
            Some("mass_kg")
        );
        assert_eq!(nearest("zzzzzzzz", &["mass_kg"]), None);
    }

    #[test]
    fn unknown_key_gets_a_suggestion_with_line() {
        let d = diags("mass_kg = 3.0\nmas_kgg = 4\n", |t| {
            t.f64_req("mass_kg", "a mass in kg", Range::Positive);
        });
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].line, 2);
        assert!(
            d[0].message.contains("did you mean \"mass_kg\""),
            "{}",
            d[0]
        );
    }

    #[test]
    fn all_problems_are_reported_at_once() {
        let d = diags("a = -1.0\nb = \"x\"\nc = nan\n", |t| {
            t.f64_req("a", "a", Range::Positive);
            t.f64_req("b", "b", Range::Any);
            t.f64_req("c", "c", Range::Any);
            t.f64_req("d", "a length in m", Range::Positive);
        });
        assert_eq!(d.len(), 4, "{d:#?}");
        assert!(
            d.iter()
                .any(|x| x.field == "a" && x.message.contains("> 0"))
        );
        assert!(
            d.iter()
                .any(|x| x.field == "b" && x.message.contains("expected a number"))
        );
        assert!(
            d.iter()
                .any(|x| x.field == "c" && x.message.contains("finite"))
        );
        assert!(
            d.iter()
                .any(|x| x.field == "d" && x.message.contains("missing"))
        );
    }

    #[test]
    fn syntax_errors_name_the_line() {
        let err = Document::parse(Path::new("t.toml"), "a = 1\nb = = 2\n")
            .err()
            .expect("syntax error");
        assert_eq!(err[0].line, 2, "{:?}", err);
    }

    #[test]
    fn nested_paths_and_arrays() {
        let d = diags("[[body]]\nname = \"a\"\n[[body]]\nname = 3\n", |t| {
            for b in t.tables("body") {
                b.str_req("name", "a body name");
                b.finish();
            }
        });
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].field, "body[2].name");
        assert_eq!(d[0].line, 4);
    }

    #[test]
    fn choices_suggest() {
        let d = diags("method = \"ndff\"\n", |t| {
            t.choice_or("method", "ndf", &["ndf", "bdf", "dopri5"]);
        });
        assert!(d[0].message.contains("did you mean \"ndf\""), "{}", d[0]);
    }
}
