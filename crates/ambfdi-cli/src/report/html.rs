//! The HTML writer of the report: escaping, numbers, the page's CSS (screen and print), headings,
//! paragraphs, tables and figures (every tag closed, text escaped, no script, no external URL):
//! each figure's SVG inline and its PNG as a data URI, so that the page alone is the report.

use std::fmt::Write;

use crate::plot::Figure;

/// Escape text for XML and HTML.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// A number with `sig` significant digits, in scientific notation outside 1e-3..1e5.
pub fn num(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "-".into()
        } else {
            format!("{v}")
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{:.*e}", sig - 1, v);
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let digits = (sig as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

pub(super) const CSS: &str = "
body { font-family: 'DejaVu Sans', Verdana, sans-serif; font-size: 15px; line-height: 1.45;
  color: #1a1a1a; max-width: 1260px; margin: 0 auto; padding: 8px 24px 40px 24px; }
h1 { font-size: 28px; margin-bottom: 4px; }
h2 { font-size: 22px; border-bottom: 2px solid #ccc; padding-bottom: 3px; margin-top: 36px; }
h3 { font-size: 17px; margin-top: 22px; }
table { border-collapse: collapse; margin: 8px 0 14px 0; }
th, td { border: 1px solid #c8c8c8; padding: 3px 8px; vertical-align: top; }
th { background: #eef1f5; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.hit { background: #fbe3e1; font-weight: bold; }
code { font-family: 'DejaVu Sans Mono', monospace; font-size: 13px; }
td.nowrap { white-space: nowrap; }
figure { margin: 16px 0 26px 0; }
figure svg { display: block; width: 100%; max-width: 1200px; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 14px; color: #333; margin-top: 4px; max-width: 1200px; }
nav ul { columns: 2; }
p.meta { color: #444; }
.ok { color: #1a7f37; font-weight: bold; }
.bad { color: #b42318; font-weight: bold; }
section.verdict { border: 3px solid #888; border-radius: 6px; padding: 2px 18px 8px 18px; margin: 14px 0 20px 0; }
section.verdict h2 { margin-top: 12px; border-bottom: none; }
section.alarm { border-color: #b42318; background: #fff6f5; }
section.healthy { border-color: #1a7f37; background: #f4fbf5; }
section.noverdict { border-color: #b7791f; background: #fffaf0; }
p.headline { font-size: 19px; font-weight: bold; }
ol.todo li { margin-bottom: 4px; }
p.caveat { font-size: 14px; color: #5a4500; background: #fff8e1; padding: 4px 8px; border-left: 4px solid #e0b000; }
@media print {
  @page { size: A4; margin: 14mm 12mm; }
  body { max-width: none; padding: 0; font-size: 10.5pt; color: #000; }
  nav, .files { display: none; }
  h2 { break-after: avoid; page-break-after: avoid; margin-top: 18px; }
  h3 { break-after: avoid; page-break-after: avoid; }
  figure, table, section.verdict { break-inside: avoid; page-break-inside: avoid; }
  figure svg { max-width: 100%; border: none; }
  section.verdict { background: none; }
  a { color: #000; text-decoration: none; }
}
";

/// A page under construction.
pub(super) struct Page {
    pub(super) o: String,
    pub(super) figure_no: usize,
}

impl Page {
    pub(super) fn raw(&mut self, s: &str) {
        self.o.push_str(s);
    }

    pub(super) fn el(&mut self, tag: &str, text: &str) {
        let _ = writeln!(self.o, "<{tag}>{}</{tag}>", escape(text));
    }

    pub(super) fn p(&mut self, text: &str) {
        self.el("p", text);
    }

    pub(super) fn h2(&mut self, id: &str, text: &str) {
        let _ = writeln!(self.o, "<h2 id=\"{}\">{}</h2>", escape(id), escape(text));
    }

    /// A table: `cells` of escaped text; numeric columns right-aligned; `hits` marks cells.
    pub(super) fn table(&mut self, head: &[&str], rows: &[Vec<Cell>]) {
        self.raw("<table>\n<thead><tr>");
        for h in head {
            let _ = write!(self.o, "<th>{}</th>", escape(h));
        }
        self.raw("</tr></thead>\n<tbody>\n");
        for r in rows {
            self.raw("<tr>");
            for c in r {
                let mut classes: Vec<&str> = Vec::new();
                if c.numeric {
                    classes.push("num");
                }
                if c.hit {
                    classes.push("hit");
                }
                if c.nowrap {
                    classes.push("nowrap");
                }
                let class = if classes.is_empty() {
                    String::new()
                } else {
                    format!(" class=\"{}\"", classes.join(" "))
                };
                if c.code {
                    let _ = write!(self.o, "<td{class}><code>{}</code></td>", escape(&c.text));
                } else {
                    let _ = write!(self.o, "<td{class}>{}</td>", escape(&c.text));
                }
            }
            self.raw("</tr>\n");
        }
        self.raw("</tbody>\n</table>\n");
    }

    pub(super) fn figure(&mut self, f: &Figure, caption: &str) {
        self.figure_no += 1;
        let frames: Vec<String> = f
            .frames
            .iter()
            .map(|r| format!("{},{},{},{}", r[0], r[1], r[2], r[3]))
            .collect();
        let _ = writeln!(
            self.o,
            "<figure id=\"fig-{name}\" data-frames=\"{frames}\" data-axes=\"{axes}\">",
            name = escape(&f.name),
            frames = frames.join(";"),
            axes = escape(&f.axis_labels.join("|")),
        );
        self.o.push_str(&inline_svg(&f.svg, &f.title));
        let _ = writeln!(
            self.o,
            "<figcaption><b>Figure {n}. {title}.</b> {cap} <span class=\"files\">PNG: <a download=\"{png}\" href=\"data:image/png;base64,{data}\">{png}</a> (also beside this page with {svg}).</span></figcaption>\n</figure>",
            n = self.figure_no,
            title = escape(&f.title),
            cap = escape(caption),
            png = escape(&f.png_file()),
            svg = escape(&f.svg_file()),
            data = base64(&f.png),
        );
    }
}

/// A figure's SVG for inlining: its root given a role and a title for screen readers.
fn inline_svg(svg: &str, title: &str) -> String {
    let body = svg.trim();
    match body.find('>') {
        Some(end) if body.starts_with("<svg") => {
            let mut o = String::with_capacity(body.len() + 64);
            o.push_str(&body[..end]);
            o.push_str(" role=\"img\">");
            o.push_str(&format!("<title>{}</title>", escape(title)));
            o.push_str(&body[end + 1..]);
            o.push('\n');
            o
        }
        _ => format!("{body}\n"),
    }
}

/// Standard base64 (RFC 4648, with padding).
pub(super) fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut o = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= c.len() {
                o.push(A[(v >> shift & 63) as usize] as char);
            } else {
                o.push('=');
            }
        }
    }
    o
}

/// A table cell.
pub(super) struct Cell {
    pub(super) text: String,
    pub(super) numeric: bool,
    pub(super) hit: bool,
    pub(super) code: bool,
    pub(super) nowrap: bool,
}

pub(super) fn t(s: impl Into<String>) -> Cell {
    Cell {
        text: s.into(),
        numeric: false,
        hit: false,
        code: false,
        nowrap: false,
    }
}

pub(super) fn n(v: f64, sig: usize) -> Cell {
    Cell {
        text: num(v, sig),
        numeric: true,
        hit: false,
        code: false,
        nowrap: false,
    }
}

pub(super) fn code(s: impl Into<String>) -> Cell {
    Cell { code: true, ..t(s) }
}

pub(super) fn find<'a>(figs: &'a [Figure], name: &str) -> Option<&'a Figure> {
    figs.iter().find(|f| f.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_escapes() {
        assert_eq!(num(1.57e-5, 3), "1.57e-5");
        assert_eq!(num(2.1e11, 3), "2.1e11");
        assert_eq!(num(0.088, 3), "0.088");
        assert_eq!(num(3000.0, 5), "3000");
        assert_eq!(num(-28.08497, 4), "-28.08");
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
        assert_eq!(base64(b""), "");
    }
}
