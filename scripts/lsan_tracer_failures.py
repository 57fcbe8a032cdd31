#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Whether every test of ctest's last failed run failed only because LeakSanitizer's own
stop-the-world tracer crashed at a process's exit ("Tracer caught signal 11", "LeakSanitizer has
encountered a fatal error"): a known intermittent fault of the sanitizer runtime, not a leak and
not a test failure (google/sanitizers#1353). scripts/test.sh then reruns those tests once.
usage: lsan_tracer_failures.py BUILD_DIR     exit 0: all such (names printed), 1: not"""
import os
import re
import sys

tmp = os.path.join(sys.argv[1], "Testing", "Temporary")
try:
    failed = [line.split(":", 1)[1].strip() for line in open(os.path.join(tmp, "LastTestsFailed.log")) if ":" in line]
    log = open(os.path.join(tmp, "LastTest.log"), errors="replace").read()
except OSError:
    sys.exit(1)
if not failed:
    sys.exit(1)
for name in failed:
    m = re.search(r'"%s" start time:(.*?)"%s" end time:' % (re.escape(name), re.escape(name)), log, re.S)
    if not m or "LeakSanitizer has encountered a fatal error" not in m.group(1) or "Tracer caught signal" not in m.group(1):
        sys.exit(1)
print(" ".join(failed))
