#!/bin/sh
# The image's entry point: `beyond-grid ARGS...`, except `demo` (the default
# command), which is `make demo`'s two steps: search MouseCats for
# ${MINUTES:-2} minutes, then render the program it found.
set -e
if [ "$#" -eq 0 ] || [ "$1" = "demo" ]; then
    out="${OUT:-out}"
    # a Ctrl-C ends the search with its files written (status 130): draw what it found so far
    beyond-grid search MouseCats --minutes "${MINUTES:-2}" --out "$out/search/mousecats" --overwrite || [ $? -eq 130 ]
    if [ ! -f "$out/search/mousecats/best.dsl" ]; then
        echo "no program found in ${MINUTES:-2} minutes (scoring the game's own policy comes first): try MINUTES=5" >&2
        exit 1
    fi
    beyond-grid render MouseCats --policy "@$out/search/mousecats/best.dsl" -o "$out/mousecats.gif"
    echo "the program: $out/search/mousecats/best.dsl; pictures: $out/search/mousecats/best.png, progress.png, $out/mousecats.gif"
    exit 0
fi
exec beyond-grid "$@"
