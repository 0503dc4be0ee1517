//! One escaping rule per sink, for every string that reaches a report, a table, a page or a
//! terminal from something cullbench does not trust (a file, a folder name, an option, a
//! manifest, a run folder, git): the strings are data, and each sink gets them as inert text.
//!
//! - Markdown text (REPORT.md, tables, claims, compare): [`md`] puts a backslash before every
//!   character that can start markup, turns line breaks into spaces and shows control
//!   characters; [`md_code`] for a value shown as code; [`md_url`] for a link destination. The
//!   result is also safe in a GFM table cell and on a terminal.
//! - HTML text and attribute values: [`html`] (`& < > " '` as entities, control characters
//!   shown).
//! - CSV fields a spreadsheet may open: [`csv_out`] quotes a leading `=`, `+`, `-`, `@`, tab
//!   or CR (a formula) with `'`; [`csv_in`] reverses it, so a run folder reads back what it wrote.
//! - A terminal (stderr, stdout): [`terminal`] shows control characters (ESC, BEL, C1,
//!   bidirectional overrides) as `\u{1b}`; [`excerpt`] also cuts a long value.
//!
//! Trusted text (our own fixed words, numbers, labels parsed from a closed list) needs none of
//! these; everything else goes through one of them at the place it is written.

use std::borrow::Cow;
use std::fmt::Write as _;

/// Whether `c` would act on a terminal or reorder text: C0 and C1 control characters, DEL, and
/// the Unicode bidirectional controls ("Trojan source": the marks LRM, RLM and ALM, the embeddings,
/// overrides and isolates) and the line and paragraph separators (a line break to some readers).
fn is_control(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{61c}'
                | '\u{200e}'
                | '\u{200f}'
                | '\u{2028}'
                | '\u{2029}'
                | '\u{202a}'..='\u{202e}'
                | '\u{2066}'..='\u{2069}'
        )
}

/// `c` as visible text: `\u{1b}`.
fn visible(out: &mut String, c: char) {
    let _ = write!(out, "\\u{{{:x}}}", c as u32);
}

/// Text for a terminal: every control character shown as `\u{..}` (line feeds and tabs kept),
/// so a file name or a commit subject cannot move the cursor, clear the screen or set a title.
pub fn terminal(s: &str) -> Cow<'_, str> {
    if !s.chars().any(|c| is_control(c) && c != '\n' && c != '\t') {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_control(c) && c != '\n' && c != '\t' {
            visible(&mut out, c);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// Text for one line of a terminal (a warning, a table row, a name): [`terminal`], and line feeds
/// and tabs shown too (`\u{a}`), so a name with a line break in it cannot start a line of its own
/// that reads as cullbench's.
pub fn one_line(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_control) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_control(c) { visible(&mut out, c) } else { out.push(c) }
    }
    Cow::Owned(out)
}

/// JSON text for a terminal or a file: serde_json escapes C0 controls, but C1 controls and the
/// bidirectional overrides stay raw; each becomes its `\uXXXX` escape (they only occur inside
/// strings, where the escape is the same character).
pub fn json(v: &impl serde::Serialize) -> String {
    visible_json(serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")))
}

/// [`json`] on one line (for a consumer that reads one object per line).
pub fn json_line(v: &impl serde::Serialize) -> String {
    visible_json(serde_json::to_string(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}")))
}

fn visible_json(text: String) -> String {
    if !text.chars().any(is_control) {
        return text;
    }
    let mut out = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if is_control(c) && c != '\n' {
            let _ = write!(out, "\\u{:04x}", c as u32);
        } else {
            out.push(c);
        }
    }
    out
}

/// Markdown text: a backslash before every character that can start inline markup anywhere
/// (`` \ ` * [ ] < | & ~ ``, and `_` at a word's edge: emphasis, code spans, links and images,
/// autolinks and raw HTML, entities, table pipes, strike-through) and before a block marker that
/// leads the text (`#`,
/// `+`, `-`, `=`, `>`, `1.`), since the text may open a block (a list item, a paragraph); line
/// breaks become spaces (a table row stays one row) and control characters are shown as
/// `\u{..}`. CommonMark reads a backslash before ASCII punctuation as that character, so the
/// rendered text is `s` itself, while plain words and labels (`angle-30-cosine`, `(none)`) stay
/// readable in the file.
pub fn md(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + s.len() / 4);
    // The digits of a leading `12.` or `12)` (an ordered list marker).
    let digits = s.bytes().take_while(u8::is_ascii_digit).count();
    let chars: Vec<char> = s.chars().collect();
    let alnum = |k: Option<&char>| k.is_some_and(|c| c.is_alphanumeric());
    for (k, (i, c)) in s.char_indices().enumerate() {
        // An underscore inside a word (`object_tests`) cannot open or close emphasis in
        // CommonMark; one at a word's edge can (`_x_`), and the text's own edges count as edges.
        let edge_underscore = c == '_' && !(k > 0 && alnum(chars.get(k - 1)) && alnum(chars.get(k + 1)));
        let block_start = i == 0 && matches!(c, '#' | '+' | '-' | '=' | '>');
        let list_marker = digits > 0 && i == digits && matches!(c, '.' | ')');
        // GitHub's autolinks of bare text (`https://x`, `www.x`, `a@b.c`): the `:` of `://`,
        // the `.` after `www` and every `@` escaped, so no link starts (the text reads the same).
        let autolink = (c == ':' && s[i..].starts_with("://"))
            || c == '@'
            || (c == '.' && i >= 3 && s[..i].to_ascii_lowercase().ends_with("www"));
        match c {
            '\n' | '\r' | '\t' => out.push(' '),
            '\\' | '`' | '*' | '[' | ']' | '<' | '|' | '&' | '~' => {
                out.push('\\');
                out.push(c);
            }
            c if block_start || list_marker || edge_underscore || autolink => {
                out.push('\\');
                out.push(c);
            }
            c if is_control(c) => visible(&mut out, c),
            c => out.push(c),
        }
    }
    out
}

/// Markdown for a value shown as code (a commit, a command, a path): a code span when `s` can
/// sit in one inertly (no backtick, pipe, line break or control character; a code span is
/// literal text, raw HTML in it is shown), else the escaped text of [`md`].
pub fn md_code(s: &str) -> String {
    if s.is_empty() || s.contains(['`', '|']) || s.chars().any(|c| c.is_control() || is_control(c)) {
        md(s)
    } else {
        format!("`{s}`")
    }
}

/// HTML text or a quoted attribute value: the five characters that can end either as entities,
/// control characters shown as `\u{..}`.
pub fn html(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\n' | '\t' => out.push(c),
            c if is_control(c) => visible(&mut out, c),
            c => out.push(c),
        }
    }
    out
}

/// The characters that make a spreadsheet read a cell as a formula when they lead it.
fn is_formula_start(c: char) -> bool {
    matches!(c, '=' | '+' | '-' | '@' | '\t' | '\r')
}

/// `s` is quotes followed by a formula character (`''=x`).
fn quoted_formula(s: &str) -> bool {
    let rest = s.trim_start_matches('\'');
    rest.len() < s.len() && rest.chars().next().is_some_and(is_formula_start)
}

/// A CSV field as written: a text that a spreadsheet would run as a formula (`=HYPERLINK(..)`,
/// `+cmd`, `@SUM`, `-1+2`) gets a leading `'`, which spreadsheets show as text; numbers (`-0.5`)
/// are left alone. Reversed exactly by [`csv_in`] (a field that already starts with quotes and
/// a formula character gets one more quote), so run folders read back what was written.
pub fn csv_out(s: &str) -> Cow<'_, str> {
    let formula = s.chars().next().is_some_and(is_formula_start) && s.trim().parse::<f64>().is_err();
    if formula || quoted_formula(s) { Cow::Owned(format!("'{s}")) } else { Cow::Borrowed(s) }
}

/// A CSV field as read: the inverse of [`csv_out`].
pub fn csv_in(s: &str) -> &str {
    if quoted_formula(s) { &s[1..] } else { s }
}

/// A path or link destination for Markdown (`![alt](dest)`): every byte outside
/// `[A-Za-z0-9/._-]` percent-encoded, so no space, parenthesis or angle bracket ends it.
pub fn md_url(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'/' | b'.' | b'_' | b'-') {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// The inverse of [`md_url`] (and of any percent-encoding): `None` for a malformed escape or
/// bytes that are not UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The first `n` characters of `s` (a commit id shortened for a table): cut at a character,
/// never inside one (a byte index panicked on an id of non-ASCII text from a foreign binary).
pub fn prefix(s: &str, n: usize) -> &str {
    s.char_indices().nth(n).map_or(s, |(i, _)| &s[..i])
}

/// A commit subject (or any one-line text) cut to `max` characters for a table or a progress
/// line, with `…` when cut (`git log` has the rest). Not escaped: the sink's rule comes after.
pub fn shorten(s: &str, max: usize) -> String {
    let mut out: String = s.chars().take(max).collect();
    if s.chars().nth(max).is_some() {
        out.push('…');
    }
    out
}

/// A value echoed in a message, cut to `max` characters (a 100 KB key is not repeated whole) and
/// made visible for the terminal.
pub fn excerpt(s: &str, max: usize) -> String {
    let n = s.chars().count();
    let cut: String = s.chars().take(max).collect();
    let cut = terminal(&cut).into_owned();
    if n > max { format!("{cut}... ({n} characters)") } else { cut }
}

/// An error message as the terminal shows it: [`terminal`], each line over [`MAX_LINE`]
/// characters cut in the middle and at most [`MAX_LINES`] lines, so a 100 KB key or value in a
/// file never floods stderr (the start and the end of each line, where the file and the error
/// are named, stay).
pub fn message(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    let mut out: Vec<String> = Vec::new();
    for l in lines.iter().take(MAX_LINES) {
        let n = l.chars().count();
        let l = if n > MAX_LINE {
            let head: String = l.chars().take(MAX_LINE / 2).collect();
            let tail: String = l.chars().skip(n - MAX_LINE / 4).collect();
            format!("{head} ... ({} characters left out) ... {tail}", n - MAX_LINE / 2 - MAX_LINE / 4)
        } else {
            l.to_string()
        };
        out.push(terminal(&l).into_owned());
    }
    if lines.len() > MAX_LINES {
        out.push(format!("... ({} more lines)", lines.len() - MAX_LINES));
    }
    out.join("\n")
}

/// The longest line [`message`] prints whole.
pub const MAX_LINE: usize = 400;
/// The most lines [`message`] prints.
pub const MAX_LINES: usize = 60;

#[cfg(test)]
mod tests {
    use super::*;

    const PAYLOADS: [&str; 14] = [
        "# heading",
        "- list",
        "12. ordered",
        "> quote",
        "~~strike~~ ![i](x.png) www.example.com",
        "a\\*b\\",
        "<script>alert(1)</script>",
        "<img src=x onerror=alert(1)>",
        "[x](javascript:alert(1))",
        "a_b_c *em* `code` | pipe _x_ __y__ snake_case_",
        "\u{1b}]0;title\u{7}\u{1b}[2J",
        "=HYPERLINK(\"http://x\")",
        "line\nbreak\r# heading",
        "&lt;script&gt; &#60;",
    ];

    /// The text and the opening tags of `doc` rendered as GitHub would (tables, strike-through).
    fn render(doc: &str) -> (String, Vec<String>) {
        use pulldown_cmark::{Event as E, Options};
        let opts = Options::ENABLE_TABLES | Options::ENABLE_STRIKETHROUGH;
        let (mut text, mut tags) = (String::new(), Vec::new());
        for e in pulldown_cmark::Parser::new_ext(doc, opts) {
            match e {
                E::Text(t) => text.push_str(&t),
                E::Start(t) => tags.push(format!("{t:?}").split([' ', '(', '{']).next().unwrap_or("").to_string()),
                E::Html(_) | E::InlineHtml(_) | E::Code(_) => panic!("{doc:?} made markup: {e:?}"),
                _ => {}
            }
        }
        (text, tags)
    }

    #[test]
    fn markdown_text_renders_as_the_literal_string() {
        let contexts: [(&str, &[&str]); 4] = [
            ("| a |\n|---|\n| {} |\n", &["Table", "TableHead", "TableCell", "TableRow", "TableCell"]),
            ("{}\n", &["Paragraph"]),
            ("- {}\n", &["List", "Item"]),
            ("text {} text\n", &["Paragraph"]),
        ];
        for p in PAYLOADS {
            let want = terminal(&p.replace(['\n', '\r', '\t'], " ")).into_owned();
            for (ctx, tags) in contexts {
                let doc = ctx.replace("{}", &md(p));
                let (text, got) = render(&doc);
                assert!(text.contains(&want), "{p:?} in {ctx:?}: the text is {text:?}");
                assert_eq!(got, *tags, "{p:?} in {ctx:?} made markup");
            }
        }
        assert_eq!(md("angle-30-cosine (none)"), "angle-30-cosine (none)");
        assert_eq!(md("-x"), "\\-x");
        assert_eq!(md("object_tests 1 -> 2"), "object_tests 1 -> 2");
        // GitHub's bare-text autolinks (not CommonMark's, so not in `render`): no `://`, `www.`
        // or `@` survives unescaped.
        assert_eq!(md("see https://evil.example"), "see https\\://evil.example");
        assert_eq!(md("www.evil.example x@evil.example"), "www\\.evil.example x\\@evil.example");
        assert_eq!(md("angle: 30"), "angle: 30");
        assert_eq!(md("a.b"), "a.b");
    }

    #[test]
    fn every_bidirectional_mark_and_line_separator_is_shown() {
        for c in
            ['\u{61c}', '\u{200e}', '\u{200f}', '\u{2028}', '\u{2029}', '\u{202a}', '\u{202e}', '\u{2066}', '\u{2069}']
        {
            let t = format!("a{c}b");
            assert_eq!(terminal(&t), format!("a\\u{{{:x}}}b", c as u32));
            assert!(!md(&t).contains(c) && !html(&t).contains(c), "{c:?}");
        }
        assert_eq!(prefix("abcdefghijk\u{e9}\u{e9}", 12), "abcdefghijk\u{e9}");
        assert_eq!(prefix("abc", 12), "abc");
    }

    #[test]
    fn html_and_terminal_text_hold_no_active_characters() {
        for p in PAYLOADS {
            let h = html(p);
            assert!(!h.contains(['<', '>', '"', '\'', '\u{1b}', '\u{7}']), "{h}");
            assert!(!terminal(p).contains(['\u{1b}', '\u{7}', '\r']));
        }
        assert_eq!(terminal("\u{202e}txt.exe"), "\\u{202e}txt.exe");
        assert_eq!(terminal("plain\n"), "plain\n");
        assert!(matches!(terminal("plain"), Cow::Borrowed(_)));
    }

    #[test]
    fn csv_formulas_are_quoted_and_read_back_exactly() {
        for s in ["=1+1", "+cmd", "-1+2", "@SUM(A1)", "\tx", "'=x", "''-y", "'x", "x", "-0.5", "1e3", "", "-"] {
            let out = csv_out(s);
            assert_eq!(csv_in(&out), s, "{s:?} -> {out:?}");
            let first = out.chars().next();
            let numeric = s.trim().parse::<f64>().is_ok();
            assert!(numeric || !first.is_some_and(is_formula_start), "{s:?} -> {out:?}");
        }
        assert_eq!(csv_out("-0.5"), "-0.5");
        assert_eq!(csv_out("=1"), "'=1");
    }

    #[test]
    fn urls_and_excerpts() {
        let u = md_url("images/a b(1)<x>.png");
        assert_eq!(u, "images/a%20b%281%29%3Cx%3E.png");
        assert_eq!(percent_decode(&u).as_deref(), Some("images/a b(1)<x>.png"));
        assert_eq!(percent_decode("%zz"), None);
        let long = "k.".repeat(50_000);
        let e = excerpt(&long, 80);
        assert!(e.len() < 120 && e.ends_with("(100000 characters)"), "{e}");
        let m = message(&format!("f.toml: key `{long}`: unknown\n{}", "x\n".repeat(500)));
        assert!(m.len() < 2 * MAX_LINE * MAX_LINES / 10 && m.starts_with("f.toml: key `k.k") && m.contains("unknown"));
    }
}
