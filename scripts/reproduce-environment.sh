#!/usr/bin/env bash
# Writes reports/environment/ (README.md and transmissibility.png): the micro-g budget of the
# nominal station-keeping case under each perturbation of the environment alone and all
# together, and the transmissibility from the Station to the lab against its closed form:
# `tethermc environment`. See scripts/reproduce-page.sh.
#
#   scripts/reproduce-environment.sh [--release]
exec "$(dirname "$0")/reproduce-page.sh" environment "$@"
