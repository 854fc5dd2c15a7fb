"""An mkdocs hook: the marker ``<!-- declared-parameters -->`` in a page becomes the table of
every declared parameter of every registered law (``cslbench.registry.declared_parameters``),
so the docs' parameter table is generated from the declarations, never copied from them."""

MARKER = "<!-- declared-parameters -->"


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


def on_page_markdown(markdown, page, config, files):
    return markdown.replace(MARKER, table()) if MARKER in markdown else markdown
