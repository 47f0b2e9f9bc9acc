"""``colorshift doctor``: what this machine gives the renderer."""

from __future__ import annotations

import click


@click.command()
def doctor():
    """Report the LLVM runtime, the Mitsuba variant `auto` picks, and package versions."""
    import importlib.metadata as md

    from colorshift.sim import llvm

    status = llvm.status()
    click.echo(f"llvm: {status.describe()}")
    for pkg in ("mitsuba", "drjit", "numpy", "colour-science", "jerlov", "OpenEXR", "trimesh"):
        try:
            click.echo(f"{pkg}: {md.version(pkg)}")
        except md.PackageNotFoundError:
            click.echo(f"{pkg}: not installed")
    from colorshift.errors import InputError

    try:
        from colorshift.sim.render.variants import choose_variant

        click.echo(f"mitsuba variant (auto): {choose_variant('auto')}")
    except ImportError:
        pass
    except InputError as exc:      # doctor reports what is missing instead of failing on it
        click.echo(f"mitsuba variant (auto): none: {exc}")
