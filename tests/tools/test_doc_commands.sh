#!/usr/bin/env bash
# Suite "doc_commands": every command of README.md and docs/*.md run by a test,
# every path and make target they name there (tests/tools/doc_commands.py), in a
# network namespace of its own (LCM ttl=0) and a folder of its own for /tmp.
# With --vcan (suite doc_commands_vcan): the docs' vcan blocks, in a vcan guest.
#   tests/tools/test_doc_commands.sh [--vcan]
set -u
cd "$(dirname "$0")/../.."
. tests/tools/netns.sh
T=$(mktemp -d /tmp/doc_commands.XXXXXX)
trap 'rm -rf "$T"' EXIT
case ${1:-} in
"" | --vcan) ;;
*) echo "usage: $0 [--vcan]" >&2; exit 2 ;;
esac
netns_run python3 tests/tools/doc_commands.py "$T" ${1:+"$1"}
