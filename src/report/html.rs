//! A self-contained HTML page: sections, paragraphs, tables and PNG figures inlined as base64
//! data URIs, with its style sheet inline, so the one file opens anywhere without a network.

use base64::Engine as _;
use std::fmt::Write as _;

/// Escapes text for HTML content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// One table row: its cells as text, and an optional `id` that tests and links can find.
#[derive(Debug, Clone, Default)]
pub struct Row {
    pub id: Option<String>,
    pub cells: Vec<String>,
    /// Background shade per cell in [0, 1] (0: none), e.g. |rho| in a correlation table.
    pub shade: Vec<f64>,
}

impl Row {
    pub fn new(cells: Vec<String>) -> Self {
        Row {
            cells,
            ..Default::default()
        }
    }

    pub fn with_id(mut self, id: String) -> Self {
        self.id = Some(id);
        self
    }
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;\
color:#222;line-height:1.4}h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}td,th{border:1px solid #ccc;\
padding:0.25em 0.6em;text-align:right}th{background:#f0f0f0}td:first-child,th:first-child\
{text-align:left}.wide{overflow-x:auto}figure{margin:1em 0}img{max-width:100%}\
figcaption{font-size:0.9em;color:#555}code{background:#f4f4f4;padding:0 0.2em}";

/// An HTML document being written, section by section.
pub struct Page {
    title: String,
    body: String,
    open_section: bool,
}

impl Page {
    pub fn new(title: &str) -> Self {
        let mut body = String::new();
        let _ = writeln!(body, "<h1>{}</h1>", escape(title));
        Page {
            title: title.to_string(),
            body,
            open_section: false,
        }
    }

    /// Starts `<section id=...>` with its heading, closing the previous one.
    pub fn section(&mut self, id: &str, heading: &str) {
        self.close_section();
        let _ = writeln!(
            self.body,
            "<section id=\"{}\">\n<h2>{}</h2>",
            escape(id),
            escape(heading)
        );
        self.open_section = true;
    }

    fn close_section(&mut self) {
        if self.open_section {
            self.body.push_str("</section>\n");
            self.open_section = false;
        }
    }

    pub fn heading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h3>{}</h3>", escape(text));
    }

    pub fn paragraph(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
    }

    /// A paragraph showing `sql`, the query that reproduces the table above it.
    pub fn query(&mut self, sql: &str) {
        let _ = writeln!(
            self.body,
            "<p>Same numbers: <code>tethermc query DIR \"{}\"</code></p>",
            escape(sql)
        );
    }

    /// A table with the header `header`; `id` names the `<table>`.
    pub fn table(&mut self, id: &str, header: &[&str], rows: &[Row]) {
        let b = &mut self.body;
        let _ = writeln!(b, "<div class=\"wide\"><table id=\"{}\">", escape(id));
        let th: String = header
            .iter()
            .map(|h| format!("<th>{}</th>", escape(h)))
            .collect();
        let _ = writeln!(b, "<tr>{th}</tr>");
        for row in rows {
            let id = row
                .id
                .as_ref()
                .map_or(String::new(), |id| format!(" id=\"{}\"", escape(id)));
            let _ = write!(b, "<tr{id}>");
            for (i, cell) in row.cells.iter().enumerate() {
                let shade = row.shade.get(i).copied().unwrap_or(0.0).clamp(0.0, 1.0);
                let style = if shade > 0.0 {
                    format!(" style=\"background:rgba(214,39,40,{:.2})\"", 0.6 * shade)
                } else {
                    String::new()
                };
                let _ = write!(b, "<td{style}>{}</td>", escape(cell));
            }
            b.push_str("</tr>\n");
        }
        b.push_str("</table></div>\n");
    }

    /// A PNG inlined as a data URI, described by `alt`, with `caption` under it.
    pub fn figure(&mut self, png: &[u8], alt: &str, caption: &str) {
        let data = base64::engine::general_purpose::STANDARD.encode(png);
        let _ = writeln!(
            self.body,
            "<figure><img alt=\"{}\" src=\"data:image/png;base64,{data}\">\
             <figcaption>{}</figcaption></figure>",
            escape(alt),
            escape(caption)
        );
    }

    /// The complete document.
    pub fn finish(mut self) -> String {
        self.close_section();
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{}</body>\n</html>\n",
            escape(&self.title),
            self.body
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_escapes_text_and_inlines_images() {
        let mut page = Page::new("a < b");
        page.section("s1", "One & two");
        page.table(
            "t",
            &["name", "value"],
            &[Row::new(vec!["x\"y".into(), "1".into()]).with_id("row-x".into())],
        );
        page.figure(&[1, 2, 3], "three bytes", "a caption");
        let html = page.finish();
        assert!(html.contains("<h1>a &lt; b</h1>"));
        assert!(html.contains("<section id=\"s1\">\n<h2>One &amp; two</h2>"));
        assert!(html.contains("<tr id=\"row-x\"><td>x&quot;y</td><td>1</td></tr>"));
        assert!(html.contains("<img alt=\"three bytes\" src=\"data:image/png;base64,AQID\">"));
        assert!(html.contains("<figcaption>a caption</figcaption>"));
        assert_eq!(html.matches("</section>").count(), 1);
        assert!(html.ends_with("</html>\n"));
    }
}
