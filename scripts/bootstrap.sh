#!/usr/bin/env bash
# Create the project's virtual environment from nothing on Debian 12.
#
#   scripts/bootstrap.sh [VENV_DIR] [PYTHON]
#
# 1. System packages (only where we are root and apt-get exists): a Python >= 3.11 with venv,
#    and libLLVM >= 16, which Dr.Jit's LLVM backend needs (Debian 12's default LLVM 14/15
#    aborts with "Cannot select ... fmaximum"; see docs/design.md section 4), and Chromium,
#    in which tests/validation/test_report_browser.py opens report.html (through Playwright,
#    from the test extra; without Chromium that test skips and says why).
# 2. The virtual environment and every Python dependency, the project installed editable.
#
# Without root it skips step 1 and says what is missing; the package then falls back to the
# scalar Mitsuba variant with one clear line at run time.
set -euo pipefail
venv="${1:-.venv}"
python="${2:-python3}"

say() { printf 'bootstrap: %s\n' "$*"; }

have_llvm16() {
    local f
    for f in /usr/lib/*/libLLVM-1[6-9]*.so* /usr/lib/*/libLLVM-[2-9][0-9]*.so* \
             /usr/lib/llvm-1[6-9]/lib/libLLVM*.so* /usr/lib/llvm-[2-9][0-9]/lib/libLLVM*.so*; do
        [ -e "$f" ] && return 0
    done
    return 1
}

python_ok() {
    command -v "$python" >/dev/null 2>&1 &&
    "$python" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1
}

need=()
python_ok || need+=(python3 python3-venv python3-dev)
have_llvm16 || need+=(libllvm19)
command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || need+=(chromium)
if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        say "installing system packages: ${need[*]}"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
    else
        say "missing system packages (${need[*]}) and not root: install them with apt-get as root"
        python_ok || { say "no Python >= 3.11 with venv: cannot continue"; exit 1; }
    fi
fi

if [ ! -x "$venv/bin/python" ]; then
    say "creating $venv"
    "$python" -m venv "$venv"
fi
say "installing colorshift and its dependencies into $venv"
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q -e '.[test,dask]'
"$venv/bin/colorshift" doctor
