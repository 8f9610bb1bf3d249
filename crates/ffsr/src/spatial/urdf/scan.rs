//! The checks on URDF text before the XML parser sees it: the size and nesting budgets, and the
//! elements this crate reads, with messages that name the link or joint, the attribute and the
//! line.
//!
//! The scan is one forward pass over the bytes with an explicit element stack (no recursion),
//! so a hostile file costs O(length) time and O(depth) memory before it is refused. It reads
//! the XML subset URDF files use — elements, attributes in `"…"` or `'…'`, text, comments,
//! `<?…?>` processing instructions and CDATA sections, each delimited as the XML parser
//! delimits it — and refuses a document type declaration (`<!DOCTYPE …>`, where entity
//! definitions could multiply the text) and the namespace declarations that the Namespaces in
//! XML recommendation forbids.
//!
//! What it checks per element (everything else is left to the parser):
//! - `<robot>` is the one top-level element; `<link>` and `<joint>` have a `name`, a joint a
//!   `type`;
//! - at most one `<inertial>` per link and one `<origin>`, `<mass>`, `<inertia>` in it; at most
//!   one `<origin>`, `<parent>`, `<child>`, `<axis>`, `<mimic>` per joint, and exactly one
//!   `<parent link=…>` and `<child link=…>` (a second copy would be dropped by the parser);
//! - the numbers this crate uses: `<origin xyz rpy>` and `<axis xyz>` three numbers,
//!   `<mass value>` and the six `<inertia>` moments one number each, all finite.

use crate::error::Error;
use std::collections::HashSet;

/// Largest URDF text parsed, bytes (4 MiB: the UR5 with its satellite is 13 KiB; the XML
/// parser's tree costs tens of bytes per byte of text, so the budget, with
/// [`MAX_URDF_ELEMENTS`], keeps it to a few hundred MB at most).
pub const MAX_URDF_BYTES: usize = 4 << 20;
/// Deepest element nesting (`<robot><link><visual><geometry><mesh>` is 5).
pub const MAX_URDF_DEPTH: usize = 32;
/// Most elements of a URDF file (each `<link>`, `<origin>`, `<mass>`, … counts one).
pub const MAX_URDF_ELEMENTS: usize = 100_000;
/// Most attributes of one element (URDF elements have at most ten; the duplicate check and
/// the look-ups stay linear).
pub const MAX_URDF_ATTRIBUTES: usize = 64;
/// Most `<link>` elements, and most `<joint>` elements (the chain has at most
/// [`MAX_JOINTS`](super::super::model::MAX_JOINTS) moving joints; fixed ones weld links).
pub const MAX_URDF_LINKS: usize = 10_000;

/// The joint types of URDF (the parser's; which of them a robot may use is checked later).
const JOINT_TYPES: &[&str] =
    &["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"];

fn bad(what: String) -> Error {
    Error::InvalidArgument { what: format!("invalid URDF: {what}") }
}

/// One element: its name, attributes (raw values), the index of its parent element and the
/// line of its start tag (from 1).
struct Element<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
    parent: Option<usize>,
    line: usize,
}

impl<'a> Element<'a> {
    fn attr(&self, name: &str) -> Option<&'a str> {
        self.attrs.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

/// A cursor over the text that counts lines as it moves.
struct Cursor<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
    counted: usize,
}

impl<'a> Cursor<'a> {
    fn bytes(&self) -> &'a [u8] {
        self.text.as_bytes()
    }
    /// The line of the current position.
    fn line(&mut self) -> usize {
        let b = self.bytes();
        self.line += b[self.counted..self.pos].iter().filter(|&&c| c == b'\n').count();
        self.counted = self.pos;
        self.line
    }
    fn starts_with(&self, s: &str) -> bool {
        self.bytes()[self.pos..].starts_with(s.as_bytes())
    }
    fn peek(&self) -> Option<u8> {
        self.bytes().get(self.pos).copied()
    }
    /// Moves past the next `end`, or errors with `what` unterminated.
    fn skip_past(&mut self, end: &str, what: &str) -> Result<(), Error> {
        let line = self.line();
        match self.text[self.pos..].find(end) {
            Some(i) => {
                self.pos += i + end.len();
                Ok(())
            }
            None => Err(bad(format!("line {line}: unterminated {what}"))),
        }
    }
    fn skip_space(&mut self) {
        while self.peek().is_some_and(|c| c.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }
    /// An XML name (anything up to whitespace, `/`, `>`, `=` or a quote).
    fn name(&mut self) -> &'a str {
        let start = self.pos;
        while self.peek().is_some_and(|c| !(c.is_ascii_whitespace() || b"/>=<\"'".contains(&c))) {
            self.pos += 1;
        }
        &self.text[start..self.pos]
    }
}

/// The namespace URIs that the Namespaces in XML recommendation reserves.
const XML_NS: &str = "http://www.w3.org/XML/1998/namespace";
const XMLNS_NS: &str = "http://www.w3.org/2000/xmlns/";

/// Whether an element or attribute name is a qualified name of Namespaces in XML: no colon, or
/// one colon between a non-empty prefix and a non-empty local part (the XML parser gives `:e`
/// the default namespace, which it then cannot print, and panics).
fn qualified(name: &str) -> bool {
    match name.split_once(':') {
        None => true,
        Some((prefix, local)) => !prefix.is_empty() && !local.is_empty() && !local.contains(':'),
    }
}

/// Errors for a namespace declaration the Namespaces in XML recommendation forbids: declaring
/// the prefix `xmlns`, binding `xml` to another URI, or another prefix (or the default) to one
/// of the reserved URIs. (The XML parser panics on a redeclared `xmlns` prefix.)
fn check_namespace(attr: &str, value: &str) -> Result<(), &'static str> {
    let prefix = match attr.strip_prefix("xmlns") {
        Some("") => None,
        Some(rest) => match rest.strip_prefix(':') {
            Some(p) => Some(p),
            None => return Ok(()),
        },
        None => return Ok(()),
    };
    match prefix {
        Some("xmlns") => Err("the prefix xmlns must not be declared"),
        Some("xml") if value != XML_NS => Err("the prefix xml is bound to its own namespace only"),
        Some("xml") => Ok(()),
        _ if value == XML_NS || value == XMLNS_NS => {
            Err("a reserved namespace (xml, xmlns) cannot be bound to another prefix")
        }
        _ => Ok(()),
    }
}

/// Scans the elements of `text` within the budgets (see the module docs).
fn elements(text: &str) -> Result<Vec<Element<'_>>, Error> {
    if text.len() > MAX_URDF_BYTES {
        return Err(bad(format!(
            "the text has {} bytes; at most {MAX_URDF_BYTES} are read",
            text.len()
        )));
    }
    let mut c = Cursor { text, pos: 0, line: 1, counted: 0 };
    let mut out: Vec<Element> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut closed_root = false;
    while let Some(i) = text[c.pos..].find('<') {
        c.pos += i;
        if c.starts_with("<!--") {
            c.skip_past("-->", "comment")?;
        } else if c.starts_with("<![CDATA[") {
            c.skip_past("]]>", "CDATA section")?;
        } else if c.starts_with("<?") {
            // As the XML parser reads it: the instruction ends at the first `>` after its first
            // `?` (`<?a ? b>` too), so no text the parser reads as elements goes unscanned.
            c.pos += 2;
            c.skip_past("?", "processing instruction")?;
            c.skip_past(">", "processing instruction")?;
        } else if c.starts_with("<!") {
            let line = c.line();
            return Err(bad(format!(
                "line {line}: a document type declaration (<!DOCTYPE …>) is not supported"
            )));
        } else if c.starts_with("</") {
            let line = c.line();
            c.pos += 2;
            let name = c.name();
            c.skip_space();
            if c.peek() != Some(b'>') {
                return Err(bad(format!("line {line}: malformed end tag </{name}")));
            }
            c.pos += 1;
            let Some(open) = stack.pop() else {
                return Err(bad(format!("line {line}: </{name}> closes no element")));
            };
            if out[open].name != name {
                return Err(bad(format!(
                    "line {line}: </{name}> closes <{}> of line {}",
                    out[open].name, out[open].line
                )));
            }
            closed_root |= stack.is_empty();
        } else {
            let line = c.line();
            c.pos += 1;
            let name = c.name();
            if name.is_empty() {
                return Err(bad(format!("line {line}: '<' starts no element")));
            }
            if !qualified(name) {
                return Err(bad(format!("line {line}: <{name}> is not a qualified XML name")));
            }
            if closed_root || (stack.is_empty() && !out.is_empty()) {
                return Err(bad(format!(
                    "line {line}: <{name}> after the end of the top-level element"
                )));
            }
            let mut attrs: Vec<(&str, &str)> = Vec::new();
            let empty = loop {
                let before = c.pos;
                c.skip_space();
                match c.peek() {
                    Some(b'>') => {
                        c.pos += 1;
                        break false;
                    }
                    Some(b'/') if c.starts_with("/>") => {
                        c.pos += 2;
                        break true;
                    }
                    None => return Err(bad(format!("line {line}: unterminated tag <{name}"))),
                    _ => {}
                }
                let attr = c.name();
                if attr.is_empty() || c.pos == before {
                    return Err(bad(format!("line {line}: malformed tag <{name}")));
                }
                c.skip_space();
                if c.peek() != Some(b'=') {
                    return Err(bad(format!(
                        "line {line}: <{name}> attribute '{attr}' has no value"
                    )));
                }
                c.pos += 1;
                c.skip_space();
                let Some(q @ (b'"' | b'\'')) = c.peek() else {
                    return Err(bad(format!(
                        "line {line}: <{name}> attribute '{attr}': the value must be quoted"
                    )));
                };
                c.pos += 1;
                let Some(len) = text[c.pos..].find(q as char) else {
                    return Err(bad(format!(
                        "line {line}: <{name}> attribute '{attr}': unterminated value"
                    )));
                };
                let value = &text[c.pos..c.pos + len];
                if value.contains('<') {
                    return Err(bad(format!(
                        "line {line}: <{name}> attribute '{attr}': '<' in a value"
                    )));
                }
                c.pos += len + 1;
                if attrs.len() == MAX_URDF_ATTRIBUTES {
                    return Err(bad(format!(
                        "line {line}: <{name}> has more than {MAX_URDF_ATTRIBUTES} attributes \
                         (the budget)"
                    )));
                }
                if attrs.iter().any(|(n, _)| *n == attr) {
                    return Err(bad(format!(
                        "line {line}: <{name}> has the attribute '{attr}' twice"
                    )));
                }
                if !qualified(attr) {
                    return Err(bad(format!(
                        "line {line}: <{name}> attribute '{attr}' is not a qualified XML name"
                    )));
                }
                check_namespace(attr, value).map_err(|why| {
                    bad(format!("line {line}: <{name}> {attr}=\"{value}\": {why}"))
                })?;
                attrs.push((attr, value));
            };
            if out.len() == MAX_URDF_ELEMENTS {
                return Err(bad(format!(
                    "line {line}: more than {MAX_URDF_ELEMENTS} elements (the budget)"
                )));
            }
            out.push(Element { name, attrs, parent: stack.last().copied(), line });
            if !empty {
                stack.push(out.len() - 1);
                if stack.len() > MAX_URDF_DEPTH {
                    return Err(bad(format!(
                        "line {line}: elements nested more than {MAX_URDF_DEPTH} deep (the budget)"
                    )));
                }
            } else {
                closed_root |= stack.is_empty();
            }
        }
    }
    if let Some(&open) = stack.last() {
        return Err(bad(format!("<{}> of line {} is not closed", out[open].name, out[open].line)));
    }
    if out.is_empty() {
        return Err(bad("no <robot> element".into()));
    }
    Ok(out)
}

/// Numbers of an attribute as the parser reads them (whitespace-separated `f64`s); `None` if
/// the value has entity references, which only the parser decodes.
fn numbers(value: &str) -> Option<Result<Vec<f64>, ()>> {
    if value.contains('&') {
        return None;
    }
    Some(value.split_whitespace().map(|v| v.parse::<f64>().map_err(drop)).collect())
}

/// Checks the text within the budgets and the elements this crate reads (module docs).
pub(super) fn check(text: &str) -> Result<(), Error> {
    let els = elements(text)?;
    let root = &els[0];
    if root.name != "robot" {
        return Err(bad(format!("the top-level element is <{}>, not <robot>", root.name)));
    }
    // The link or joint an element belongs to, for messages.
    let owner = |mut i: usize| -> Option<usize> {
        while let Some(p) = els[i].parent {
            if p == 0 {
                return Some(i);
            }
            i = p;
        }
        None
    };
    let label = |i: usize| match els[i].attr("name") {
        Some(n) => format!("{} '{n}'", els[i].name),
        None => format!("<{}> of line {}", els[i].name, els[i].line),
    };
    let (mut links, mut joints) = (0usize, 0usize);
    // Counts of the children that may appear once, per parent element.
    let mut seen: HashSet<(usize, &str)> = HashSet::new();
    for (i, e) in els.iter().enumerate().skip(1) {
        let Some(top) = owner(i) else { continue };
        let top_el = &els[top];
        if top_el.name != "link" && top_el.name != "joint" {
            continue;
        }
        let at = |what: String| bad(format!("{} (line {}): {what}", label(top), e.line));
        if i == top {
            let name = e.attr("name").ok_or_else(|| at("has no 'name' attribute".into()))?;
            if name.trim().is_empty() {
                return Err(at("the 'name' attribute is empty".into()));
            }
            let count = if e.name == "link" { &mut links } else { &mut joints };
            *count += 1;
            if *count > MAX_URDF_LINKS {
                return Err(at(format!("more than {MAX_URDF_LINKS} <{}> elements", e.name)));
            }
            if e.name == "joint" {
                let kind = e.attr("type").ok_or_else(|| at("has no 'type' attribute".into()))?;
                if !JOINT_TYPES.contains(&kind) {
                    return Err(at(format!(
                        "type '{kind}' is not a URDF joint type ({})",
                        JOINT_TYPES.join(", ")
                    )));
                }
            }
            continue;
        }
        let parent = e.parent.expect("below a top-level element");
        let path = if parent == top {
            format!("<{}>", e.name)
        } else {
            format!("<{}> <{}>", els[parent].name, e.name)
        };
        let once: &[&str] = match (top_el.name, els[parent].name) {
            ("link", "link") => &["inertial"],
            ("link", "inertial") => &["origin", "mass", "inertia"],
            ("link", "visual") => &["origin", "geometry", "material"],
            ("link", "collision") => &["origin", "geometry"],
            ("joint", "joint") => &["origin", "parent", "child", "axis", "mimic", "limit"],
            _ => &[],
        };
        if once.contains(&e.name) && !seen.insert((parent, e.name)) {
            return Err(at(format!("{path} appears twice")));
        }
        let wanted: &[(&str, usize, bool)] = match (top_el.name, els[parent].name, e.name) {
            ("link", "inertial", "origin") | ("joint", "joint", "origin") => {
                &[("xyz", 3, false), ("rpy", 3, false)]
            }
            ("link", "inertial", "mass") => &[("value", 1, true)],
            ("link", "inertial", "inertia") => &[
                ("ixx", 1, true),
                ("ixy", 1, true),
                ("ixz", 1, true),
                ("iyy", 1, true),
                ("iyz", 1, true),
                ("izz", 1, true),
            ],
            ("joint", "joint", "axis") => &[("xyz", 3, true)],
            ("joint", "joint", "parent" | "child") => {
                if e.attr("link").is_none() {
                    return Err(at(format!("{path} has no 'link' attribute")));
                }
                &[]
            }
            _ => &[],
        };
        for &(attr, n, required) in wanted {
            let Some(value) = e.attr(attr) else {
                if required {
                    return Err(at(format!("{path} has no '{attr}' attribute")));
                }
                continue;
            };
            match numbers(value) {
                None => {}
                Some(Ok(v)) if v.len() == n && !v.iter().all(|x| x.is_finite()) => {
                    return Err(at(format!("{path} {attr}=\"{value}\" has non-finite numbers")));
                }
                Some(Ok(v)) if v.len() == n => {}
                Some(_) => {
                    let count = if n == 1 { "one number".into() } else { format!("{n} numbers") };
                    return Err(at(format!("{path} {attr}=\"{value}\" must be {count}")));
                }
            }
        }
    }
    // The children the parser requires, named here with their link or joint.
    for (i, e) in els.iter().enumerate().skip(1) {
        let Some(top) = owner(i) else { continue };
        let parent_name = e.parent.map(|p| els[p].name);
        let needed: &[&str] = match (els[top].name, parent_name, e.name) {
            ("joint", Some("robot"), "joint") => &["parent", "child"],
            ("link", Some("link"), "inertial") => &["mass", "inertia"],
            ("link", Some("link"), "visual" | "collision") => &["geometry"],
            _ => &[],
        };
        for part in needed {
            if !seen.contains(&(i, *part)) {
                let what = if i == top { String::new() } else { format!(" <{}>", e.name) };
                return Err(bad(format!("{} (line {}){what} has no <{part}>", label(top), e.line)));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(text: &str) -> String {
        check(text).unwrap_err().to_string()
    }

    #[test]
    fn budgets_refuse_just_past_the_limit() {
        // Depth: MAX_URDF_DEPTH nested elements pass the scan, one more is refused.
        let nest =
            |d: usize| format!("<robot>{}{}</robot>", "<a>".repeat(d - 1), "</a>".repeat(d - 1));
        assert!(elements(&nest(MAX_URDF_DEPTH)).is_ok());
        assert!(msg(&nest(MAX_URDF_DEPTH + 1)).contains("nested more than 32"));
        // A deep nesting far past it is refused at the budget, without recursion.
        assert!(msg(&nest(200_000)).contains("nested more than"));
        // Elements.
        let many = |n: usize| format!("<robot>{}</robot>", "<a/>".repeat(n - 1));
        assert!(elements(&many(MAX_URDF_ELEMENTS)).is_ok());
        assert!(msg(&many(MAX_URDF_ELEMENTS + 1)).contains("elements (the budget)"));
        // Bytes.
        let pad = |n: usize| format!("<robot>{}</robot>", " ".repeat(n - 15));
        assert!(elements(&pad(MAX_URDF_BYTES)).is_ok());
        assert!(msg(&pad(MAX_URDF_BYTES + 1)).contains("at most 4194304"));
        // Attributes of one element.
        let attrs = |n: usize| {
            let a: String = (0..n).map(|i| format!(" a{i}=\"\"")).collect();
            format!("<robot{a}/>")
        };
        assert!(elements(&attrs(MAX_URDF_ATTRIBUTES)).is_ok());
        assert!(msg(&attrs(MAX_URDF_ATTRIBUTES + 1)).contains("more than 64 attributes"));
        // Links.
        let links = |n: usize| {
            let l: String = (0..n).map(|i| format!("<link name=\"l{i}\"/>")).collect();
            format!("<robot>{l}</robot>")
        };
        assert!(check(&links(MAX_URDF_LINKS)).is_ok());
        assert!(msg(&links(MAX_URDF_LINKS + 1)).contains("more than 10000 <link>"));
    }

    #[test]
    fn malformed_text_is_refused_with_the_line() {
        for (text, want) in [
            ("<robot><link name=\"a\"></robot>", "line 1: </robot> closes <link>"),
            ("<robot>\n<link name=\"a\">", "<link> of line 2 is not closed"),
            ("<!DOCTYPE r [<!ENTITY a \"aa\">]><robot/>", "document type"),
            ("<robot/><robot/>", "after the end"),
            ("<robot><!-- x </robot>", "unterminated comment"),
            ("<robot a=1/>", "must be quoted"),
            ("<robot a=\"1\" a=\"2\"/>", "twice"),
            ("", "no <robot>"),
            ("<urdf/>", "not <robot>"),
            ("<robot xmlns:xmlns=\"g1\"/>", "the prefix xmlns must not be declared"),
            ("<robot :e=\"e\" xmlns=\"g\"/>", "attribute ':e' is not a qualified XML name"),
            ("<robot e:=\"e\"/>", "attribute 'e:' is not a qualified XML name"),
            ("<robot a:b:c=\"e\"/>", "attribute 'a:b:c' is not a qualified"),
            ("<:robot/>", "<:robot> is not a qualified XML name"),
            ("<robot xmlns:xml=\"g\"/>", "the prefix xml is bound to its own namespace only"),
            ("<robot xmlns:a=\"http://www.w3.org/2000/xmlns/\"/>", "reserved namespace"),
            ("<robot xmlns=\"http://www.w3.org/XML/1998/namespace\"/>", "reserved namespace"),
        ] {
            let m = msg(text);
            assert!(m.contains(want), "{text}: {m}");
        }
        // Comments, CDATA and processing instructions are skipped; `>` inside a quoted value
        // does not end the tag.
        assert!(
            check("<?xml version=\"1.0\"?><!-- <x> --><robot name='a>b'><![CDATA[<y>]]></robot>")
                .is_ok()
        );
        // A processing instruction ends where the XML parser ends it, at the first `>` after
        // a `?`: the element after `<?x ? y>` is scanned.
        assert!(msg("<?x ? y><robot xmlns:xmlns=\"g\"/>").contains("xmlns must not"));
        assert!(msg("<?x ? y><robot><a></robot>?>").contains("closes <a>"));
        // Ordinary namespace declarations (xacro's) pass.
        let xacro = "<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\" \
                     xmlns:xml=\"http://www.w3.org/XML/1998/namespace\" xmlns=\"\"/>";
        assert!(check(xacro).is_ok());
    }

    #[test]
    fn element_errors_name_the_link_or_joint_and_the_attribute() {
        let j = |inner: &str| {
            format!("<robot><joint name=\"j1\" type=\"fixed\">{inner}</joint></robot>")
        };
        for (text, want) in [
            (j("<child link=\"b\"/>"), "joint 'j1' (line 1) has no <parent>"),
            (
                j("<parent lnk=\"a\"/><child link=\"b\"/>"),
                "joint 'j1' (line 1): <parent> has no 'link'",
            ),
            (
                j("<parent link=\"a\"/><parent link=\"c\"/><child link=\"b\"/>"),
                "joint 'j1' (line 1): <parent> appears twice",
            ),
            (
                j("<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 a 1\"/>"),
                "joint 'j1' (line 1): <axis> xyz=\"0 a 1\" must be 3 numbers",
            ),
            (
                j("<parent link=\"a\"/><child link=\"b\"/><origin rpy=\"0 inf 0\"/>"),
                "<origin> rpy=\"0 inf 0\" has non-finite numbers",
            ),
            (
                "<robot><joint type=\"fixed\"/></robot>".into(),
                "<joint> of line 1 (line 1): has no 'name'",
            ),
            ("<robot><joint name=\"k\"/></robot>".into(), "joint 'k' (line 1): has no 'type'"),
            (
                "<robot><joint name=\"k\" type=\"hinge\"/></robot>".into(),
                "joint 'k' (line 1): type 'hinge' is not a URDF joint type (revolute,",
            ),
            (
                "<robot><link name=\"a\"><inertial><mass/></inertial></link></robot>".into(),
                "link 'a' (line 1): <inertial> <mass> has no 'value'",
            ),
            (
                "<robot><link name=\"a\"><inertial><mass value=\"1\"/></inertial></link></robot>"
                    .into(),
                "link 'a' (line 1) <inertial> has no <inertia>",
            ),
            (
                "<robot><link name=\"a\"><visual><origin/></visual></link></robot>".into(),
                "link 'a' (line 1) <visual> has no <geometry>",
            ),
            (
                "<robot><link name=\"a\"><inertial/><inertial/></link></robot>".into(),
                "link 'a' (line 1): <inertial> appears twice",
            ),
            (
                "<robot><link name=\"a\"><inertial><inertia ixx=\"1\"/></inertial></link></robot>"
                    .into(),
                "link 'a' (line 1): <inertial> <inertia> has no 'ixy'",
            ),
        ] {
            let m = msg(&text);
            assert!(m.contains(want), "{text}: {m}");
        }
    }
}
