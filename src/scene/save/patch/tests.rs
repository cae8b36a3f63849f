use super::super::tree;
use super::*;

/// `file` patched from `old` to `new` (all three whole RON values).
fn patched(file: &str, old: &str, new: &str) -> String {
    let (f, o, n) = (tree::parse(file), tree::parse(old), tree::parse(new));
    let (f, o, n) = (f.expect("file"), o.expect("old"), n.expect("new"));
    let doc = |text, node| Doc { text, node };
    let mut edits = Edits::default();
    let layout = Layout {
        newline: "\n",
        inline: false,
    };
    patch_value(
        doc(file, &f),
        doc(old, &o),
        doc(new, &n),
        layout,
        &mut edits,
    );
    edits.apply(file).expect("edits apart")
}

const FILE: &str = "// A box.\n(\n    // where\n    position: (1.0, 2.0, 3.0), // metres\n\n    hitbox: Some((scale: (1.0, 1.0, 1.0), solid: true)),\n    light: Some(Point(\n        range: Some(4.0),\n        colors: (r: 1.0),\n    )),\n)\n";
const OLD: &str = "(\n    position: (1.0, 2.0, 3.0),\n    hitbox: Some((\n        scale: (1.0, 1.0, 1.0),\n        solid: true,\n    )),\n    light: Some(Point(\n        range: Some(4.0),\n        colors: (\n            r: 1.0,\n        ),\n    )),\n)";

#[test]
fn a_changed_value_is_the_only_change() {
    let new = OLD.replace("(1.0, 2.0, 3.0)", "(1.0, 2.5, 3.0)");
    let want = FILE.replace("(1.0, 2.0, 3.0)", "(1.0, 2.5, 3.0)");
    assert_eq!(patched(FILE, OLD, &new), want);
    assert_eq!(
        patched(FILE, OLD, OLD),
        FILE,
        "nothing changed: nothing edited"
    );
}

#[test]
fn a_change_deep_inside_keeps_the_layout_around_it() {
    // One-line hitbox in the file: its new part goes in on that line.
    let new = OLD.replace("solid: true", "solid: false");
    let want = FILE.replace("solid: true", "solid: false");
    assert_eq!(patched(FILE, OLD, &new), want);
    // A variant's field inside Some(Point(...)).
    let new = OLD.replace("Some(4.0)", "Some(6.5)");
    assert_eq!(
        patched(FILE, OLD, &new),
        FILE.replace("Some(4.0)", "Some(6.5)")
    );
}

#[test]
fn another_variant_replaces_the_value_reindented() {
    let new = OLD.replace(
        "Some(Point(\n        range: Some(4.0),",
        "Some(Spot(\n        inner: 10.0,\n        range: Some(4.0),",
    );
    let out = patched(FILE, OLD, &new);
    assert!(
        out.contains("    light: Some(Spot(\n        inner: 10.0,\n        range: Some(4.0),\n        colors: (\n            r: 1.0,\n        ),\n    )),\n)"),
        "{out}"
    );
    assert!(
        out.starts_with("// A box.\n(\n    // where\n    position: (1.0, 2.0, 3.0), // metres\n")
    );
}

#[test]
fn fields_are_added_after_the_last_and_removed_with_their_line() {
    let new = OLD.replace(
        "    position: (1.0, 2.0, 3.0),\n",
        "    position: (1.0, 2.0, 3.0),\n    scale: (2.0, 2.0, 2.0),\n",
    );
    let out = patched(FILE, OLD, &new);
    assert_eq!(
        out,
        FILE.replace("    )),\n)\n", "    )),\n    scale: (2.0, 2.0, 2.0),\n)\n")
    );
    // The hitbox goes: its line goes, the comment above the position stays.
    let start = OLD.find("    hitbox").expect("hitbox");
    let end = OLD.find("    light").expect("light");
    let new = format!("{}{}", &OLD[..start], &OLD[end..]);
    let out = patched(FILE, OLD, &new);
    let start = FILE.find("    hitbox").expect("hitbox");
    let end = FILE.find("    light").expect("light");
    assert_eq!(out, format!("{}{}", &FILE[..start], &FILE[end..]));
}

#[test]
fn one_line_structs_stay_on_one_line() {
    let file = "(position: (0.0, 1.0, 0.0), name: Some(\"wall\"), solid: true)";
    let old = "(\n    position: (0.0, 1.0, 0.0),\n    name: Some(\"wall\"),\n    solid: true,\n)";
    let new = "(\n    position: (0.0, 1.0, 0.0),\n    name: Some(\"wall\"),\n    hitbox: Some((\n        scale: (1.0, 1.0, 1.0),\n    )),\n)";
    assert_eq!(
        patched(file, old, new),
        "(position: (0.0, 1.0, 0.0), name: Some(\"wall\"), hitbox: Some((scale: (1.0, 1.0, 1.0))))",
        "the last field removed with the comma before it, the new one added inline"
    );
    let new = "(\n    name: Some(\"wall\"),\n    solid: true,\n)";
    assert_eq!(
        patched(file, old, new),
        "(name: Some(\"wall\"), solid: true)"
    );
}

fn list_patched(file: &str, old: &str, new: &str, matching: &[Option<usize>]) -> String {
    let (f, o, n) = (tree::parse(file), tree::parse(old), tree::parse(new));
    let (f, o, n) = (f.expect("file"), o.expect("old"), n.expect("new"));
    let doc = |text, node| Doc { text, node };
    let mut edits = Edits::default();
    patch_list(
        doc(file, &f),
        doc(old, &o),
        doc(new, &n),
        matching,
        "\n",
        &mut edits,
    )
    .expect("lists");
    edits.apply(file).expect("edits apart")
}

#[test]
fn list_items_are_appended_removed_and_patched_in_place() {
    let file = "[\n    // first\n    (a: 1),\n    (a: 2), // second\n    (a: 3)\n]";
    let old = "[\n    (\n        a: 1,\n    ),\n    (\n        a: 2,\n    ),\n    (\n        a: 3,\n    ),\n]";
    // The second goes, the third changes, a fourth comes.
    let new = "[\n    (\n        a: 1,\n    ),\n    (\n        a: 30,\n    ),\n    (\n        a: 4,\n    ),\n]";
    let out = list_patched(file, old, new, &[Some(0), Some(2), None]);
    assert_eq!(
        out,
        "[\n    // first\n    (a: 1),\n    (a: 30),\n    (\n        a: 4,\n    ),\n]"
    );
    let emptied = list_patched(file, old, "[\n    (\n        a: 9,\n    ),\n]", &[None]);
    assert_eq!(emptied, "[\n    (\n        a: 9,\n    ),\n    // first\n]");
    let empty = list_patched("[]", "[]", "[\n    (\n        a: 9,\n    ),\n]", &[None]);
    assert_eq!(
        empty, "[(a: 9)]",
        "an empty list on one line gets the item on that line"
    );
}

#[test]
fn compact_joins_pretty_text_without_trailing_commas() {
    assert_eq!(
        compact("Some((\n    scale: (1.0, 2.0, 3.0),\n    solid: true,\n))"),
        "Some((scale: (1.0, 2.0, 3.0), solid: true))"
    );
    assert_eq!(compact("[\n    1,\n    2,\n]"), "[1, 2]");
}
