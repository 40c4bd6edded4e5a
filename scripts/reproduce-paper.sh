#!/usr/bin/env bash
# Reproduces the paper's Figs. 4a-f and 5a-f and the table of every figure it states into
# reports/paper/ (PNG figures and README.md): `tethermc paper`. See scripts/reproduce-page.sh.
#
#   scripts/reproduce-paper.sh [--release]
exec "$(dirname "$0")/reproduce-page.sh" paper "$@"
