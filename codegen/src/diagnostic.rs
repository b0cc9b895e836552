//! Errors located in a source file, rendered the way good Rust tools do it: `path:line:column:
//! message` as text, and with [`miette`] a snippet of the file with the span marked and a hint.

use std::fmt;
use std::ops::Range;

use miette::{LabeledSpan, NamedSource, SourceCode};

/// What is wrong at one place of one file.
#[derive(Debug)]
pub struct SourceError {
    /// The file, as the user named it.
    pub path: String,
    /// 1-based line of the offending value.
    pub line: usize,
    /// 1-based column of the offending value.
    pub column: usize,
    /// What is wrong and what is expected.
    pub message: String,
    /// A hint, such as the nearest valid key to an unknown one.
    pub help: Option<String>,
    source: NamedSource<String>,
    span: Range<usize>,
}

impl SourceError {
    /// An error at byte `span` of `text`, the contents of `path`.
    pub fn new(
        text: &str,
        path: &str,
        span: Range<usize>,
        message: impl Into<String>,
    ) -> SourceError {
        let message = message.into();
        let start = span.start.min(text.len());
        let end = span.end.clamp(start, text.len());
        let (line, column) = line_column(text, start);
        SourceError {
            path: path.to_string(),
            line,
            column,
            help: suggestion(&message),
            message,
            source: NamedSource::new(path, text.to_string()),
            span: start..end,
        }
    }
}

impl SourceError {
    /// The same error with a hint.
    pub fn with_help(mut self, help: impl Into<String>) -> SourceError {
        self.help = Some(help.into());
        self
    }
}

/// The candidate nearest to `name` by edit distance, when it is close enough to be a typo.
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let (best, distance) = candidates
        .into_iter()
        .map(|c| (c, strsim::levenshtein(name, c)))
        .min_by_key(|&(_, d)| d)?;
    (distance <= name.len().max(3) / 2 + 1).then_some(best)
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.path, self.line, self.column, self.message
        )
    }
}

impl std::error::Error for SourceError {}

impl miette::Diagnostic for SourceError {
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let label = LabeledSpan::new_with_span(Some("here".into()), self.span.clone());
        Some(Box::new(std::iter::once(label)))
    }
}

/// The 1-based line and column (in characters) of a byte offset of `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" (and unknown variants): the
/// nearest expected name, when one is close.
fn suggestion(message: &str) -> Option<String> {
    let rest = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))?;
    let (unknown, expected) = rest.split_once('`')?;
    let candidates = expected.split('`').skip(1).step_by(2);
    nearest(unknown, candidates).map(|best| format!("did you mean `{best}`?"))
}

pub use crate::values::{MAX_MAGNITUDE, MIN_MAGNITUDE, out_of_range};

/// The first number of the TOML `text` that is not finite (`nan`, `inf`, or a literal too
/// large for f64), with its span and how it is written; `None` when there is none or the text
/// does not parse (the typed parse reports that).
pub fn first_non_finite(text: &str) -> Option<(Range<usize>, String)> {
    first_number_where(text, |x| !x.is_finite())
}

/// The first number of the TOML `text` that is finite but out of range: larger in magnitude
/// than [`MAX_MAGNITUDE`], or non-zero and smaller than [`MIN_MAGNITUDE`]; with its span and
/// what is wrong, naming the value as written.
pub fn first_out_of_range(text: &str) -> Option<(Range<usize>, String)> {
    let (span, written) = first_number_where(text, |x| x.is_finite() && out_of_range(x))?;
    Some((span, out_of_range_message(&written)))
}

/// Why the value written `written` is out of range.
pub fn out_of_range_message(written: &str) -> String {
    format!(
        "`{written}` is out of range: every number must be 0 or of a magnitude between {MIN_MAGNITUDE:e} and {MAX_MAGNITUDE:e} (SI units)"
    )
}

/// The first number (float or integer) of the TOML `text` for which `bad` holds.
fn first_number_where(text: &str, bad: impl Fn(f64) -> bool) -> Option<(Range<usize>, String)> {
    let table = toml::de::DeTable::parse(text).ok()?;
    first_in_table(table.get_ref(), &bad)
}

fn first_in_table(
    table: &toml::de::DeTable<'_>,
    bad: &dyn Fn(f64) -> bool,
) -> Option<(Range<usize>, String)> {
    table.values().find_map(|v| first_in_value(v, bad))
}

fn first_in_value(
    value: &toml::Spanned<toml::de::DeValue<'_>>,
    bad: &dyn Fn(f64) -> bool,
) -> Option<(Range<usize>, String)> {
    let number = |written: &str| {
        let parsed = written.replace('_', "").parse::<f64>().unwrap_or(f64::NAN);
        bad(parsed).then(|| (value.span(), written.to_string()))
    };
    match value.get_ref() {
        toml::de::DeValue::Float(f) => number(f.as_str()),
        toml::de::DeValue::Integer(i) if i.radix() == 10 => number(i.as_str()),
        toml::de::DeValue::Array(items) => items.iter().find_map(|v| first_in_value(v, bad)),
        toml::de::DeValue::Table(table) => first_in_table(table, bad),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_key_is_suggested() {
        let m = "unknown field `dampin`, expected one of `name`, `point`, `stiffness`, `damping`, `free_length`";
        assert_eq!(suggestion(m).as_deref(), Some("did you mean `damping`?"));
        let m = "unknown field `colour`, expected one of `name`, `point`";
        assert_eq!(suggestion(m), None, "nothing close: no suggestion");
        let m = "unknown variant `revolut`, expected `revolute` or `prismatic`";
        assert_eq!(suggestion(m).as_deref(), Some("did you mean `revolute`?"));
    }

    #[test]
    fn positions_are_one_based_characters() {
        assert_eq!(line_column("ab\ncdé\nf", 0), (1, 1));
        assert_eq!(line_column("ab\ncdé\nf", 3), (2, 1));
        assert_eq!(line_column("ab\ncdé\nf", 8), (3, 1));
    }
}
