//! Text for markup outputs (SVG, VTK, report.html): what XML 1.0 cannot hold, and escaping of
//! markup characters.

/// Replaces what XML 1.0 forbids even when escaped (control characters, U+FFFE/U+FFFF):
/// a label from a user must never make a file unreadable.
pub fn clean(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\u{0}'..='\u{1f}' | '\u{7f}' => ' ',
            '\u{fffe}' | '\u{ffff}' => '\u{fffd}',
            c => c,
        })
        .collect()
}

/// The entity of a markup character, or `None` for a character that stands for itself.
fn entity(c: char) -> Option<&'static str> {
    match c {
        '&' => Some("&amp;"),
        '<' => Some("&lt;"),
        '>' => Some("&gt;"),
        '"' => Some("&quot;"),
        '\'' => Some("&apos;"),
        _ => None,
    }
}

/// Appends `text` with the markup characters escaped.
pub fn push_escaped(s: &mut String, text: &str) {
    for c in text.chars() {
        match entity(c) {
            Some(e) => s.push_str(e),
            None => s.push(c),
        }
    }
}

/// The same escaping as askama's escaper for report.html (cli/askama.toml), so the report's
/// text is escaped as the SVG and VTK files' is.
#[derive(Debug, Clone, Copy)]
pub struct Markup;

impl askama::filters::Escaper for Markup {
    fn write_escaped_str<W: std::fmt::Write>(&self, mut dest: W, text: &str) -> std::fmt::Result {
        let mut rest = text;
        while let Some((at, c)) = rest.char_indices().find(|&(_, c)| entity(c).is_some()) {
            dest.write_str(&rest[..at])?;
            dest.write_str(entity(c).unwrap_or_default())?;
            rest = &rest[at + c.len_utf8()..];
        }
        dest.write_str(rest)
    }
}
