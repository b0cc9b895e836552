//! The URDF text as the dynamics need it: well-formed XML, checked with line and column, and
//! without what has no effect on dynamics (`<visual>`, `<collision>`, `<material>`, `<gazebo>`),
//! whose content (a `<texture/>` without a file, a mesh format) would otherwise fail the parse of
//! a file whose dynamics are fine.

use quick_xml::Reader;
use quick_xml::events::Event;

/// Elements dropped with everything inside them.
const IGNORED: [&[u8]; 4] = [b"visual", b"collision", b"material", b"gazebo"];

/// `text` without the ignored elements; an error at `line:column` when it is not well-formed.
pub fn dynamics_only(text: &str) -> Result<String, String> {
    let mut reader = Reader::from_str(text);
    let mut cuts: Vec<(usize, usize)> = Vec::new();
    // The open elements, with where each starts; `skipping` is the depth inside an ignored one.
    let mut open: Vec<(Vec<u8>, usize)> = Vec::new();
    let mut skipping: Option<(usize, usize)> = None;
    loop {
        let before = reader.buffer_position() as usize;
        let event = reader.read_event().map_err(|e| {
            let at = reader.error_position() as usize;
            format!("{}: the XML is not well-formed: {e}", line_column(text, at))
        })?;
        let after = reader.buffer_position() as usize;
        match event {
            Event::Start(e) => {
                let name = e.name().as_ref().to_vec();
                if skipping.is_none() && IGNORED.contains(&name.as_slice()) {
                    skipping = Some((before, open.len()));
                }
                open.push((name, before));
            }
            Event::End(_) => {
                open.pop();
                if let Some((start, depth)) = skipping
                    && open.len() == depth
                {
                    cuts.push((start, after));
                    skipping = None;
                }
            }
            Event::Empty(e) if skipping.is_none() && IGNORED.contains(&e.name().as_ref()) => {
                cuts.push((before, after));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some((name, start)) = open.last() {
        return Err(format!(
            "{}: the element <{}> is not closed before the end of the file",
            line_column(text, *start),
            String::from_utf8_lossy(name)
        ));
    }
    let mut out = String::with_capacity(text.len());
    let mut from = 0;
    for (start, end) in cuts {
        out.push_str(&text[from..start]);
        from = end;
    }
    out.push_str(&text[from..]);
    Ok(out)
}

/// `line:column` (1-based) of the element `<kind name="name"` in `text`, if it has one.
pub fn element_position(text: &str, kind: &str, name: &str) -> Option<String> {
    let open = format!("<{kind}");
    text.match_indices(&open).find_map(|(at, _)| {
        let rest = &text[at + open.len()..];
        let tag = &rest[..rest.find('>').unwrap_or(rest.len())];
        let named = [format!("name=\"{name}\""), format!("name='{name}'")]
            .iter()
            .any(|attribute| tag.contains(attribute.as_str()));
        let whole_word = rest.starts_with(char::is_whitespace);
        (named && whole_word).then(|| line_column(text, at))
    })
}

/// `line:column` (1-based) of byte `at` of `text`.
fn line_column(text: &str, at: usize) -> String {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("{line}:{column}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_are_found_by_kind_and_name() {
        let text = "<robot>\n  <link name=\"a\"/>\n  <linked name=\"b\"/>\n  <link\n name='b'>\n</link></robot>";
        assert_eq!(element_position(text, "link", "a").as_deref(), Some("2:3"));
        assert_eq!(element_position(text, "link", "b").as_deref(), Some("4:3"));
        assert_eq!(element_position(text, "joint", "a"), None);
    }

    #[test]
    fn visuals_go_and_the_rest_stays() {
        let text = "<robot>\n  <link name=\"a\">\n    <visual><material name=\"m\"><texture/></material></visual>\n    <collision/>\n    <inertial/>\n  </link>\n</robot>\n";
        let kept = dynamics_only(text).unwrap();
        assert_eq!(
            kept,
            "<robot>\n  <link name=\"a\">\n    \n    \n    <inertial/>\n  </link>\n</robot>\n"
        );
    }

    #[test]
    fn broken_xml_is_located() {
        let e = dynamics_only("<robot>\n  <link name=\"a\">\n  </joint>\n</robot>\n").unwrap_err();
        assert!(e.starts_with("3:"), "{e}");
        let e = dynamics_only("<robot>\n  <link name=\"a\">\n").unwrap_err();
        assert!(
            e.starts_with("2:3: the element <link> is not closed"),
            "{e}"
        );
    }
}
