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


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _usage_error(exc: click.exceptions.UsageError) -> str:
    """click's usage error as one line: the command, what is wrong, where help is."""
    ctx = exc.ctx
    where = ctx.command_path if ctx is not None else "colorshift"
    return f"{_one_line(exc.format_message())} (see {where} --help)"


def main(argv=None) -> int:
    """Run the command line; every failure is one line ``colorshift: error: ...`` on stderr.

    Exit codes: 0 done, 1 a check failed (e.g. --check-reference) or an internal error, 2 bad
    input (including click's usage errors and files that cannot be read or written), 130
    interrupted. ``COLORSHIFT_DEBUG=1`` shows library warnings and the traceback of an internal
    error.
    """
    import os
    import warnings

    debug = os.environ.get("COLORSHIFT_DEBUG", "") not in ("", "0")
    with warnings.catch_warnings():
        if not debug:
            # Library warnings (numpy's divide-by-zero, OpenEXR, matplotlib) are not messages for
            # the user: the project says what matters in its own words.
            warnings.simplefilter("ignore")
        try:
            # Without standalone mode click returns a command's ctx.exit(n) / Exit(n) code.
            rv = cli.main(args=argv, prog_name="colorshift", standalone_mode=False)
        except InputError as exc:
            click.echo(f"colorshift: error: {_one_line(exc)}", err=True)
            return 2
        except click.exceptions.Abort:
            click.echo("colorshift: interrupted", err=True)
            return 130
        except click.exceptions.UsageError as exc:
            click.echo(f"colorshift: error: {_usage_error(exc)}", err=True)
            return 2
        except click.exceptions.ClickException as exc:
            if type(exc).show is not click.exceptions.ClickException.show:
                exc.show()            # the project's own (e.g. `dataset verify`: not whole, exit 1)
            else:
                click.echo(f"colorshift: error: {_one_line(exc.format_message())}", err=True)
            return exc.exit_code
        except click.exceptions.Exit as exc:
            return exc.exit_code
        except KeyboardInterrupt:
            click.echo("colorshift: interrupted", err=True)
            return 130
        except OSError as exc:
            # A full disk, a read-only or /proc folder, a permission: the file and the reason.
            name = f" {exc.filename}" if exc.filename else ""
            click.echo(f"colorshift: error: cannot read or write{name}: {exc.strerror or exc}", err=True)
            return 2
        except MemoryError:
            click.echo("colorshift: error: out of memory; make the image smaller or lower render.spp",
                       err=True)
            return 2
        except Exception as exc:  # a bug: one line, the traceback only on request
            if debug:
                raise
            click.echo(f"colorshift: internal error: {type(exc).__name__}: {_one_line(exc)[:300]} "
                       "(rerun with COLORSHIFT_DEBUG=1 for the traceback and report it)", err=True)
            return 1
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
