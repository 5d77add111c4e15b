#!/bin/sh
# Print the path of a working Python interpreter of the given version (e.g. 3.13),
# or nothing. Tries, in order: pythonX.Y on PATH (skipped when it is a pyenv shim
# for a version not selected), pyenv's installation, ~/.pyenv/versions/X.Y*,
# uv's managed Pythons and /usr/bin/pythonX.Y.
version="$1"
works() { [ -n "$1" ] && "$1" -c "import sys; sys.exit(sys.version_info[:2] != tuple(map(int, '$version'.split('.'))))" >/dev/null 2>&1; }
for candidate in \
    "$(command -v "python$version" 2>/dev/null)" \
    "$(pyenv prefix "$version" 2>/dev/null | head -n 1)/bin/python$version" \
    $(ls -d "$HOME"/.pyenv/versions/"$version"*/bin/python"$version" 2>/dev/null | sort -r) \
    "$(uv python find "$version" 2>/dev/null)" \
    "/usr/bin/python$version"; do
    if works "$candidate"; then
        echo "$candidate"
        exit 0
    fi
done
exit 0
