//! The small XML parser of the `.vtu` and NiftySim readers: elements, attributes (entities
//! decoded) and text, no DTD, into a flat arena ([`Doc`]; no recursion, so no stack overflow on
//! deeply nested input). It stops at a `.vtu` `<AppendedData>` section, whose raw bytes are not
//! XML.

use crate::diagnostics::{show, SyntaxError};

/// An element: name, attributes (entities decoded), children (arena ids), text ranges.
#[derive(Debug)]
pub(crate) struct Elem {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<usize>,
    pub text: Vec<(usize, usize)>,
    /// Byte offset of the `<` of the start tag.
    pub pos: usize,
}

impl Elem {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// A parsed document: the arena (index 0 is the root element when present) and, when an
/// `<AppendedData>` element was found, its encoding attribute and the offset just after `_`.
pub(crate) struct Doc {
    pub elems: Vec<Elem>,
    pub roots: Vec<usize>,
    pub appended: Option<(String, usize, usize)>,
}

impl Doc {
    pub fn children<'d>(&'d self, e: usize, name: &'d str) -> impl Iterator<Item = usize> + 'd {
        self.elems
            .get(e)
            .map(|el| el.children.as_slice())
            .unwrap_or(&[])
            .iter()
            .copied()
            .filter(move |&c| self.elems.get(c).is_some_and(|x| x.name == name))
    }

    pub fn child(&self, e: usize, name: &str) -> Option<usize> {
        self.children(e, name).next()
    }

    /// The name of element `e` (empty for an id out of range).
    pub fn name(&self, e: usize) -> &str {
        self.elems.get(e).map(|x| x.name.as_str()).unwrap_or("")
    }

    /// The value of attribute `name` of element `e`.
    pub fn attr(&self, e: usize, name: &str) -> Option<&str> {
        self.elems.get(e).and_then(|x| x.attr(name))
    }

    /// The byte offset of the start tag of element `e` (0 for an id out of range).
    pub fn pos(&self, e: usize) -> usize {
        self.elems.get(e).map(|x| x.pos).unwrap_or(0)
    }

    /// The whitespace-separated tokens of the direct text of element `e` of the document parsed
    /// from `b`, with their byte offsets.
    pub fn tokens<'a>(&'a self, b: &'a [u8], e: usize) -> Tokens<'a> {
        Tokens {
            b,
            ranges: self.elems.get(e).map(|x| x.text.as_slice()).unwrap_or(&[]),
            range: 0,
            pos: 0,
        }
    }
}

/// Whitespace-separated tokens of the direct text of an element, with their byte offsets
/// ([`Doc::tokens`]).
pub(crate) struct Tokens<'a> {
    b: &'a [u8],
    ranges: &'a [(usize, usize)],
    range: usize,
    pos: usize,
}

impl<'a> Iterator for Tokens<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let &(start, end) = self.ranges.get(self.range)?;
            let end = end.min(self.b.len());
            let mut p = self.pos.max(start);
            while p < end && self.b[p].is_ascii_whitespace() {
                p += 1;
            }
            if p >= end {
                self.range += 1;
                self.pos = 0;
                continue;
            }
            let s = p;
            while p < end && !self.b[p].is_ascii_whitespace() {
                p += 1;
            }
            self.pos = p;
            return Some((s, &self.b[s..p]));
        }
    }
}

fn decode_entities(raw: &str) -> String {
    if !raw.contains('&') {
        return raw.to_owned();
    }
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let after = &rest[i..];
        let end = after.find(';').filter(|&e| e <= 12);
        let decoded = end.and_then(|e| {
            let ent = &after[1..e];
            let c = match ent {
                "lt" => Some('<'),
                "gt" => Some('>'),
                "amp" => Some('&'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                _ => {
                    let code = if let Some(h) =
                        ent.strip_prefix("#x").or_else(|| ent.strip_prefix("#X"))
                    {
                        u32::from_str_radix(h, 16).ok()
                    } else {
                        ent.strip_prefix('#').and_then(|d| d.parse::<u32>().ok())
                    };
                    code.and_then(char::from_u32)
                }
            };
            c.map(|c| (c, e))
        });
        match decoded {
            Some((c, e)) => {
                out.push(c);
                rest = &after[e + 1..];
            }
            None => {
                out.push('&');
                rest = &after[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

fn find(b: &[u8], from: usize, pat: &[u8]) -> Option<usize> {
    b.get(from..)?
        .windows(pat.len())
        .position(|w| w == pat)
        .map(|p| p + from)
}

fn is_name_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b':' | b'-' | b'.') || c >= 0x80
}

/// Parses the document `b`.
pub(crate) fn parse(b: &[u8]) -> Result<Doc, SyntaxError> {
    let mut elems: Vec<Elem> = Vec::new();
    let mut roots = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut appended = None;
    let mut pos = 0;
    let unterminated = |at: usize, what: &str, close: &str| {
        SyntaxError::new(b, at, format!("{what} closed by '{close}'"), "end of file")
    };
    while pos < b.len() {
        let Some(lt) = b[pos..].iter().position(|&c| c == b'<').map(|p| p + pos) else {
            if let Some(&top) = stack.last() {
                elems[top].text.push((pos, b.len()));
            }
            break;
        };
        if lt > pos {
            if let Some(&top) = stack.last() {
                elems[top].text.push((pos, lt));
            } else if b[pos..lt].iter().any(|c| !c.is_ascii_whitespace()) {
                // Tolerate a byte-order mark before the prolog.
                let t = &b[pos..lt];
                if !(pos == 0 && t == b"\xEF\xBB\xBF") {
                    return Err(SyntaxError::new(b, pos, "'<'", show(t)));
                }
            }
        }
        let rest = &b[lt..];
        if rest.starts_with(b"<?") {
            let end = find(b, lt + 2, b"?>").ok_or_else(|| unterminated(lt, "'<?'", "?>"))?;
            pos = end + 2;
        } else if rest.starts_with(b"<!--") {
            let end = find(b, lt + 4, b"-->").ok_or_else(|| unterminated(lt, "comment", "-->"))?;
            pos = end + 3;
        } else if rest.starts_with(b"<![CDATA[") {
            let end = find(b, lt + 9, b"]]>").ok_or_else(|| unterminated(lt, "CDATA", "]]>"))?;
            if let Some(&top) = stack.last() {
                elems[top].text.push((lt + 9, end));
            }
            pos = end + 3;
        } else if rest.starts_with(b"<!") {
            let end = find(b, lt + 2, b">").ok_or_else(|| unterminated(lt, "'<!'", ">"))?;
            pos = end + 1;
        } else if rest.starts_with(b"</") {
            let end = find(b, lt + 2, b">").ok_or_else(|| unterminated(lt, "end tag", ">"))?;
            let name = String::from_utf8_lossy(&b[lt + 2..end]).trim().to_owned();
            match stack.pop() {
                Some(top) if elems[top].name == name => {}
                Some(top) => {
                    return Err(SyntaxError::new(
                        b,
                        lt,
                        format!("</{}>", elems[top].name),
                        format!("</{name}>"),
                    ))
                }
                None => {
                    return Err(SyntaxError::new(
                        b,
                        lt,
                        "no end tag after the root",
                        format!("</{name}>"),
                    ))
                }
            }
            pos = end + 1;
        } else {
            // Start tag.
            let mut i = lt + 1;
            while i < b.len() && is_name_char(b[i]) {
                i += 1;
            }
            if i == lt + 1 {
                return Err(SyntaxError::new(
                    b,
                    lt,
                    "an element name after '<'",
                    show(&b[lt..(lt + 10).min(b.len())]),
                ));
            }
            let name = String::from_utf8_lossy(&b[lt + 1..i]).into_owned();
            let mut attrs = Vec::new();
            let self_closing;
            loop {
                while i < b.len() && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                match b.get(i) {
                    None => return Err(unterminated(lt, &format!("start tag <{name}"), ">")),
                    Some(b'>') => {
                        self_closing = false;
                        i += 1;
                        break;
                    }
                    Some(b'/') => {
                        if b.get(i + 1) != Some(&b'>') {
                            return Err(SyntaxError::new(
                                b,
                                i,
                                "'/>'",
                                show(&b[i..(i + 2).min(b.len())]),
                            ));
                        }
                        self_closing = true;
                        i += 2;
                        break;
                    }
                    Some(_) => {
                        let k0 = i;
                        while i < b.len() && is_name_char(b[i]) {
                            i += 1;
                        }
                        if i == k0 {
                            return Err(SyntaxError::new(
                                b,
                                i,
                                "an attribute name",
                                show(&b[i..(i + 1).min(b.len())]),
                            ));
                        }
                        let key = String::from_utf8_lossy(&b[k0..i]).into_owned();
                        while i < b.len() && b[i].is_ascii_whitespace() {
                            i += 1;
                        }
                        if b.get(i) != Some(&b'=') {
                            return Err(SyntaxError::new(
                                b,
                                i,
                                format!("'=' after attribute {key}"),
                                show(b.get(i..(i + 1).min(b.len())).unwrap_or(b"")),
                            ));
                        }
                        i += 1;
                        while i < b.len() && b[i].is_ascii_whitespace() {
                            i += 1;
                        }
                        let q = match b.get(i) {
                            Some(&q) if q == b'"' || q == b'\'' => q,
                            other => {
                                return Err(SyntaxError::new(
                                    b,
                                    i,
                                    format!("a quoted value for attribute {key}"),
                                    other
                                        .map(|c| show([*c]))
                                        .unwrap_or_else(|| "end of file".into()),
                                ))
                            }
                        };
                        let v0 = i + 1;
                        let v1 = b[v0.min(b.len())..]
                            .iter()
                            .position(|&c| c == q)
                            .map(|p| p + v0)
                            .ok_or_else(|| {
                                unterminated(i, &format!("value of attribute {key}"), "a quote")
                            })?;
                        let value = decode_entities(&String::from_utf8_lossy(&b[v0..v1]));
                        attrs.push((key, value));
                        i = v1 + 1;
                    }
                }
            }
            let id = elems.len();
            elems.push(Elem {
                name,
                attrs,
                children: Vec::new(),
                text: Vec::new(),
                pos: lt,
            });
            match stack.last() {
                Some(&parent) => elems[parent].children.push(id),
                None => {
                    if !roots.is_empty() {
                        return Err(SyntaxError::new(
                            b,
                            lt,
                            "a single root element",
                            format!("<{}>", elems[id].name),
                        ));
                    }
                    roots.push(id)
                }
            }
            pos = i;
            if elems[id].name == "AppendedData" && !self_closing {
                // The rest may be raw bytes: stop parsing XML here.
                let mut j = i;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                let encoding = elems[id].attr("encoding").unwrap_or("raw").to_owned();
                if b.get(j) != Some(&b'_') {
                    return Err(SyntaxError::new(
                        b,
                        j,
                        "'_' starting the appended data",
                        show(&b[j.min(b.len())..(j + 1).min(b.len())]),
                    ));
                }
                appended = Some((encoding, j + 1, lt));
                stack.clear();
                break;
            }
            if !self_closing {
                stack.push(id);
            }
        }
    }
    if let Some(&top) = stack.last() {
        return Err(unterminated(
            elems[top].pos,
            &format!("<{}>", elems[top].name),
            &format!("</{}>", elems[top].name),
        ));
    }
    if roots.is_empty() {
        return Err(SyntaxError::new(
            b,
            b.len(),
            "a root element <VTKFile>",
            "end of file",
        ));
    }
    Ok(Doc {
        elems,
        roots,
        appended,
    })
}
