#!/bin/sh
# The product binary ($1) carries no test fault: none of their words is in it (issue 20).
# The same scan must find them in spheremap-faulty ($2), or it could find nothing anywhere.
product=$1 faulty=$2
command -v strings >/dev/null || { echo "skipped: no strings here (binutils)"; exit 77; }
scan() { strings "$1" | grep -i -e SPHEREMAP_DECODER_TEST -e slow-start -e misbehav; }
if ! scan "$faulty" >/dev/null; then
    echo "the scan finds no fault word even in $faulty: it cannot find them in the product either"
    exit 1
fi
if scan "$product"; then
    echo "$product carries the test faults (above: what the scan found)"
    exit 1
fi
echo "no fault word in $product"
