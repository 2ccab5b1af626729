# Sourced by scripts/run and scripts/test: make (once) and enter the project's virtual environment.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PYTHON="${PYTHON:-python3}"
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "quadtrack needs Python >= 3.11; set PYTHON=/path/to/python3.11" >&2
    exit 2
fi
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
    .venv/bin/python -m pip install --quiet --upgrade pip
fi

# install_once SPEC: `pip install -e SPEC`, unless the last install was of the same SPEC with the
# same pyproject.toml and .venv still imports quadtrack from this checkout. An editable install
# serves later edits of the sources as they are (and a reinstall on every call cost seconds).
install_once() {
    local stamp=.venv/.quadtrack-install
    local want have
    want="$1 $(.venv/bin/python -c 'import hashlib; print(hashlib.sha256(open("pyproject.toml", "rb").read()).hexdigest())')"
    have="$(.venv/bin/python -c 'import quadtrack; print(quadtrack.__file__)' 2>/dev/null || true)"
    if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ "$have" = "$PWD/src/quadtrack/__init__.py" ]; then
        return
    fi
    .venv/bin/python -m pip install --quiet -e "$1"
    echo "$want" >"$stamp"
}
