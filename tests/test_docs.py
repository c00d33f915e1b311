"""The style pages are LAMMPS doc pages (reStructuredText as in LAMMPS's doc/src) and list the
keywords the styles parse."""
import io
import re

import docutils.core
import docutils.nodes
import pytest
from docutils.parsers.rst import Directive, directives, roles

from conftest import ROOT

DOC = ROOT / "doc"
PAGES = sorted(DOC.glob("*.rst"))
STYLES = {"fix_vcsph": "fix vcsph", "pair_vcsph": "pair_style vcsph", "compute_vcsph_atom": "compute vcsph/atom"}
# the sections of a LAMMPS style page, in LAMMPS's order; the info section's title differs by
# kind of style (fix: "Restart, fix_modify, ...", pair: "Mixing, shift, ...", compute: "Output info")
SECTIONS = ["Syntax", "Examples", "Description", None, "Restrictions", "Related commands", "Default"]


class _Index(Directive):
    # Sphinx's index directive, which docutils alone does not know: it only feeds the index
    required_arguments, final_argument_whitespace = 1, True

    def run(self):
        return []


directives.register_directive("index", _Index)
roles.register_generic_role("doc", docutils.nodes.reference)  # Sphinx's :doc: cross-reference
roles.register_generic_role("ref", docutils.nodes.reference)  # Sphinx's :ref: to a label


def _parse(path):
    warnings = io.StringIO()
    tree = docutils.core.publish_doctree(
        path.read_text(), source_path=str(path),
        settings_overrides={"report_level": 2, "halt_level": 5, "warning_stream": warnings,
                            "syntax_highlight": "none"})
    return tree, warnings.getvalue()


def test_the_style_pages_and_the_limits_page_are_rst():
    assert {p.stem for p in PAGES} == set(STYLES) | {"granular_limits", "fix_vcsph_errors"}


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_page_parses_without_warnings(path):
    # every docutils warning (a broken table, an unclosed literal, a title underline too short)
    # is a page Sphinx would render wrong
    _, warnings = _parse(path)
    assert warnings == ""


@pytest.mark.parametrize("stem", sorted(STYLES))
def test_style_page_has_lammps_layout(stem):
    text = (DOC / f"{stem}.rst").read_text()
    assert text.startswith(f".. index:: {STYLES[stem]}\n")
    tree, _ = _parse(DOC / f"{stem}.rst")
    title = tree.next_node(docutils.nodes.title).astext()
    assert title == f"{STYLES[stem]} command"
    # docutils lifts the page title to the document's; its sections are then the top level
    sections = [s[0].astext() for s in tree.children if isinstance(s, docutils.nodes.section)]
    assert len(sections) == len(SECTIONS), sections
    for got, want in zip(sections, SECTIONS):
        assert want is None or got == want, sections


def test_cross_references_to_vcsph_pages_resolve():
    # :doc:`text <target>` to one of our pages must name a page that exists here (those to
    # LAMMPS's own pages resolve in LAMMPS's doc tree)
    ours = {p.stem for p in PAGES}
    checked = 0
    for path in PAGES:
        for target in re.findall(r":doc:`(?:[^`<]*<)?([^`>]+)>?`", path.read_text()):
            if "vcsph" in target or "granular" in target:
                assert target in ours, (path.name, target)
                checked += 1
    assert checked >= 10, checked  # the pages link each other: the pattern still finds them


def _parsed_keywords(source):
    return set(re.findall(r'strcmp\(arg\[iarg\], "([a-z]+)"\) == 0', (ROOT / "src/USER-VCSPH" / source).read_text()))


def _documented_keywords(stem):
    # the Syntax bullet "keyword = ``a`` or ``b`` ...", which may wrap over lines
    m = re.search(r"^- keyword = (.*?)\n\n", (DOC / f"{stem}.rst").read_text(), re.S | re.M)
    return set(re.findall(r"``([a-z]+)``", m.group(1)))


@pytest.mark.parametrize("stem,source", [("fix_vcsph", "fix_vcsph.cpp"), ("pair_vcsph", "pair_vcsph.cpp")])
def test_syntax_lists_exactly_the_keywords_the_style_parses(stem, source):
    parsed, documented = _parsed_keywords(source), _documented_keywords(stem)
    assert len(parsed) >= 2  # the pattern still matches the parser's keyword tests
    assert parsed == documented, (parsed - documented, documented - parsed)
    if stem == "fix_vcsph":  # the unknown-keyword ERROR lists them too (a third copy)
        text = (ROOT / "src/USER-VCSPH" / source).read_text()
        m = re.search(r'Unknown fix vcsph keyword: \{\} \(the keywords: (.*?)\)",', text, re.S)
        listed = set(re.sub(r'"\s*"', "", m.group(1)).split())
        assert listed == parsed, (listed - parsed, parsed - listed)


def test_python_reference_names_every_public_function():
    # doc/python.md's reference table must name each public function and class that the package's
    # modules define (not the ones they import): a new helper without a line there fails, and so
    # does a line for a name that no longer exists
    import inspect

    import vcsph
    from vcsph import _plugin, analysis, demo, lattice, scenes

    text = (DOC / "python.md").read_text()
    ref = text[text.index("## Reference: every public name"):]
    rows = {}
    for line in ref.splitlines():
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if len(cells) == 3 and cells[0].startswith("`vcsph"):
            mod = cells[0].strip("`")
            rows.setdefault(mod, set()).update(re.findall(r"`(\w+)", cells[1]))
    for mod, shown in ((vcsph, vcsph), (_plugin, vcsph), (scenes, scenes), (analysis, analysis),
                       (lattice, lattice), (demo, demo)):
        public = {n for n, o in vars(mod).items() if not n.startswith("_")
                  and (inspect.isfunction(o) or inspect.isclass(o)) and o.__module__ == mod.__name__}
        assert public, mod.__name__
        missing = public - rows.get(shown.__name__, set())
        assert not missing, f"doc/python.md's reference lacks {shown.__name__}: {sorted(missing)}"
    for mod, names in rows.items():
        m = {"vcsph": vcsph, "vcsph.scenes": scenes, "vcsph.analysis": analysis, "vcsph.lattice": lattice,
             "vcsph.demo": demo}[mod]
        gone = {n for n in names if not hasattr(m, n)}
        assert not gone, f"doc/python.md names {mod}.{sorted(gone)}, which the package lacks"


def test_the_3d_example_calls_in_python_md_write_the_example_decks():
    # python.md quotes the calls that give the 3D example decks, since dim=3 alone keeps the
    # 2D sizes (a Python user review got 107616 atoms for the bucket): each quoted call must
    # write one of scenes.EXAMPLES' decks, and every 3D example must be quoted
    from vcsph import scenes
    text = (DOC / "python.md").read_text()
    block = re.search(r"The 3D example decks\s+are these calls.*?```python\n(.*?)```", text, re.S)
    assert block, "python.md lost its block of 3D example calls"
    calls = [c for c in block.group(1).splitlines() if c.strip()]
    decks = {rel: fn() for rel, fn in scenes.EXAMPLES.items()}
    quoted = set()
    for c in calls:
        out = eval(c, {"scenes": scenes})
        match = [rel for rel, d in decks.items() if d == out]
        assert match, f"{c} writes no example deck"
        quoted.update(match)
    assert quoted == {rel for rel in decks if rel.endswith("-3d")}, quoted


def test_every_builder_argument_is_in_its_docstring():
    # python.md promises help(builder) lists its arguments (a Python user review: hydrostatic's
    # named none); a new argument that neither the docstring nor scenes._SHARED_ARGS names fails
    import inspect
    from vcsph import scenes
    for name, fn in vars(scenes).items():
        if not (inspect.isfunction(fn) and fn.__module__ == scenes.__name__) or name.startswith("_"):
            continue
        doc = inspect.getdoc(fn) or ""
        missing = [p for p in inspect.signature(fn).parameters
                   if p != "kw" and not re.search(rf"\b{re.escape(p)}\b", doc)]
        assert not missing, f"scenes.{name}: {missing} not in its docstring"


def test_citations_name_labels_of_their_own_page():
    # :ref:`text <label>` must name a ``.. _label:`` of the same page (Sphinx resolves labels
    # across the whole doc tree, so a label missing here would leave a broken link in LAMMPS's)
    cited = 0
    for path in PAGES:
        text = path.read_text()
        labels = set(re.findall(r"^\.\. _([\w-]+):$", text, re.M))
        for target in re.findall(r":ref:`[^`<]*<([^`>]+)>`", text):
            assert target in labels, (path.name, target)
            cited += 1
    assert cited >= 8, cited  # the style pages cite their references
