//! Text for XML outputs (SVG): what XML 1.0 cannot hold, and escaping of markup characters.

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

/// Appends `text` with the markup characters escaped.
pub fn push_escaped(s: &mut String, text: &str) {
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
}
