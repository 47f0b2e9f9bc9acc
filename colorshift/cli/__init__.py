"""The ``colorshift`` command line.

Each subcommand lives in its own module under :mod:`colorshift.cli.commands` and imports its heavy
dependencies (Mitsuba, matplotlib) only when it runs, so ``colorshift --help`` is instant.

Bad input anywhere raises :class:`colorshift.errors.InputError`; :func:`main` prints its one-line
message as ``colorshift: error: ...`` and exits with status 2, without a traceback.
"""

from __future__ import annotations

import sys

import click

from colorshift import __version__
from colorshift.errors import InputError

from colorshift.cli.commands import COMMANDS


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="colorshift")
def cli():
    """colorshift: spectral simulation of underwater photo pairs (with and without a red
    filter) and a validation harness for colour-shift ranging.

    Typical use: `colorshift optics` to inspect water, `colorshift render SCENE.toml` for an
    image pair with ground truth, `colorshift estimate` for distance maps, `colorshift validate`
    for error and D_max studies, `colorshift demo` for the whole chain.
    """


for command in COMMANDS:
    cli.add_command(command)


def main(argv=None) -> int:
    try:
        # Without standalone mode click returns a command's ctx.exit(n) / Exit(n) code.
        rv = cli.main(args=argv, prog_name="colorshift", standalone_mode=False)
    except InputError as exc:
        click.echo(f"colorshift: error: {exc}", err=True)
        return 2
    except click.exceptions.Abort:
        click.echo("colorshift: interrupted", err=True)
        return 130
    except click.exceptions.ClickException as exc:
        exc.show()
        return exc.exit_code
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except KeyboardInterrupt:
        click.echo("colorshift: interrupted", err=True)
        return 130
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
