//! One checker of a file's numbers for every file robofish reads (the fish file, the tank
//! file): a number outside its rule is an error naming the file, line, column, key and value,
//! and what is allowed.

use super::error::FileError;
use std::path::Path;
use toml::Spanned;

/// Checks numbers against their rules, naming the key on failure.
pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
    pub(super) text: &'a str,
}

impl Checker<'_> {
    /// A finite number that `ok` accepts; otherwise the error says `allowed`.
    pub(super) fn num(
        &self,
        key: &str,
        v: &Spanned<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, FileError> {
        let x = *v.get_ref();
        if x.is_finite() && ok(x) {
            Ok(x)
        } else {
            Err(self.invalid(key, v.span(), super::error::number(x), allowed.to_string()))
        }
    }

    /// A number from `lo` to `hi` (inclusive): the range of values a fish or a tank of this
    /// kind can have, so that a typo (a mass of 1e300, a length of zero) is refused rather
    /// than used.
    pub(super) fn within(
        &self,
        key: &str,
        v: &Spanned<f64>,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, FileError> {
        self.num(
            key,
            v,
            |x| (lo..=hi).contains(&x),
            format!("it must be from {lo} to {hi} {unit}").trim_end(),
        )
    }

    /// The error for `key`'s `value` at `span`, with what is allowed.
    pub(super) fn invalid(
        &self,
        key: &str,
        span: std::ops::Range<usize>,
        value: String,
        allowed: String,
    ) -> FileError {
        FileError::invalid(self.path, self.text, span, key, value, allowed)
    }
}
