"""``colorshift materials``: the named materials, where each spectrum comes from."""

from __future__ import annotations

import json

import click


@click.command()
@click.option("--kind", type=click.Choice(["all", "measured", "modelled", "standard"]), default="all",
              show_default=True, help="Which materials to list.")
@click.option("--format", "fmt", type=click.Choice(["table", "json", "markdown"]), default="table",
              show_default=True, help="Output format (markdown is the table in docs/materials.md).")
def materials(kind, fmt):
    """List the named materials with their source (citation, DOI, caveat).

    Example: colorshift materials --kind measured
    """
    from colorshift.sim.scene.materials import MATERIALS, describe

    rows = [describe(n) for n in MATERIALS]
    rows = [r for r in rows if kind == "all" or r["kind"] == kind]
    if fmt == "json":
        click.echo(json.dumps(rows, indent=2))
        return
    if fmt == "markdown":
        click.echo("| name | group | measured nm | what | source (DOI or URL) | caveat |")
        click.echo("|---|---|---|---|---|---|")
        for r in rows:
            span = "" if r["measured_nm"] is None else f"{r['measured_nm'][0]:g}-{r['measured_nm'][1]:g}"
            click.echo(f"| `{r['name']}` | {r['group']} | {span} | {r['quantity']} | {r['citation']}"
                       f"{'; ' + r['doi'] if r['doi'] else ''} | {r['caveat']} |")
        return
    click.echo(f"{'name':<28} {'kind':<9} {'group':<9} {'nm':<9} source")
    for r in rows:
        span = "" if r["measured_nm"] is None else f"{r['measured_nm'][0]:g}-{r['measured_nm'][1]:g}"
        src = r["doi"] or r["citation"][:60]
        click.echo(f"{r['name']:<28} {r['kind']:<9} {r['group']:<9} {span:<9} {src}")
        if r["caveat"]:
            click.echo(f"{'':<28} caveat: {r['caveat']}")
