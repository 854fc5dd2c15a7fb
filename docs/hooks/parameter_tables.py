"""An mkdocs hook: the marker ``<!-- declared-parameters -->`` in a page becomes the table of
every declared parameter of every registered law (``cslbench.registry.declared_parameters``),
and ``<!-- registered-quantities -->`` the table of every registered calibration quantity
(``cslbench.registry.quantities``), so the docs' tables are generated from the declarations,
never copied from them."""

MARKER = "<!-- declared-parameters -->"
QUANTITIES_MARKER = "<!-- registered-quantities -->"


def table() -> str:
    from cslbench import registry

    rows = [
        "| parameter | unit | valid range | what it is | can be freed |",
        "|---|---|---|---|---|",
    ]
    for name, p in registry.declared_parameters().items():
        rng = p.describe().removesuffix(p.unit).strip()
        rows.append(f"| `{name}` | {p.unit} | {rng} | {p.description} | {'no (static)' if p.static else 'yes'} |")
    return "\n".join(rows)


def quantity_table() -> str:
    from cslbench import registry
    from cslbench.calibration.quantities import quantity

    rows = ["| quantity | unit | specimen | measured as | its own target fields |", "|---|---|---|---|---|"]
    for name in registry.quantities.names():
        q = quantity(name)
        fields = ", ".join(f"`{f}`" for f in q.fields) or "none"
        rows.append(f"| `{name}` | {q.unit} | {q.specimen} | {q.description} | {fields} |")
    return "\n".join(rows)


def on_page_markdown(markdown, page, config, files):
    if MARKER in markdown:
        markdown = markdown.replace(MARKER, table())
    if QUANTITIES_MARKER in markdown:
        markdown = markdown.replace(QUANTITIES_MARKER, quantity_table())
    return markdown
