#!/usr/bin/python3
"""dozer-sim's candump log read by independent tools: python-can's CanutilsLogReader parses the
file, canmatrix decodes each frame with config/can/dozer.dbc, and the signals are checked against
the simulator's ground truth (truth.csv, meta.json) of the same run.

Usage: candump_test.py DOZER_SIM SOURCE_DIR WORK_DIR
Runs a 20 s in-process gentle pass with --candump. Debian's python3 (/usr/bin/python3) on
purpose: python3-can and python3-canmatrix are Debian packages (deploy/install-deps.sh).
"""
import bisect
import csv
import json
import logging
import os
import shutil
import subprocess
import sys

import can
import canmatrix.formats

logging.disable(logging.WARNING)  # canmatrix announces optional formats it lacks

sim, src, work = sys.argv[1:4]
run = os.path.join(work, 'candump-run')
shutil.rmtree(run, ignore_errors=True)
os.makedirs(run)
log = os.path.join(run, 'can.log')
subprocess.run([sim, '--in-process', '--scenario', os.path.join(src, 'config/scenarios/gentle.yaml'),
                '--duration', '20', '--out', run, '--candump', log,
                '--control-config', os.path.join(src, 'config/control.yaml'),
                '--mapping-config', os.path.join(src, 'config/mapping.yaml')],
               check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=src)

db = canmatrix.formats.loadp_flat(os.path.join(src, 'config/can/dozer.dbc'))
frames_by_id = {f.arbitration_id.id: f for f in db.frames}
meta = json.load(open(os.path.join(run, 'meta.json')))
epoch = meta['epoch_ns'] * 1e-9
truth = list(csv.DictReader(open(os.path.join(run, 'truth.csv'))))
truth_t = [float(r['t']) for r in truth]

failures = []


def check(ok, what):
    print(('ok   ' if ok else 'FAIL ') + what)
    if not ok:
        failures.append(what)


counts = {}
decoded = []  # (t, name, signals)
standard = 0
for m in can.CanutilsLogReader(log):
    standard += 0 if m.is_extended_id else 1
    f = frames_by_id.get(m.arbitration_id)
    if f is None:
        failures.append(f'frame id {m.arbitration_id:08X} not in the DBC')
        continue
    counts[f.name] = counts.get(f.name, 0) + 1
    sig = {k: float(v.phys_value) for k, v in f.decode(bytes(m.data)).items()}
    decoded.append((m.timestamp - epoch, f.name, sig))

check(standard == 0, f'every frame is a J1939 (extended) frame ({standard} standard)')
# Every message of the DBC is on the bus; the simulator's own count of the frames it sent.
for name in ('ARI', 'ACCS', 'SSI', 'TRACK_SPEED', 'HST_PRESSURE', 'BLADE_JOINT', 'OPERATOR_JOYSTICK',
             'LIFT_VALVE_STATUS', 'LIFT_VALVE_CMD'):
    check(counts.get(name, 0) > 0, f'{name}: {counts.get(name, 0)} frames')
sent = sum(n for k, n in counts.items() if k != 'LIFT_VALVE_CMD')
check(sent == meta['counters']['can_frames'], f'sensor frames in the log {sent} == simulator sent {meta["counters"]["can_frames"]}')
check(counts.get('LIFT_VALVE_STATUS') == meta['counters']['valve_status_frames'], 'LIFT_VALVE_STATUS count == simulator')
# 20 s at 200 Hz (control's 5 ms cycle), once engaged
check(3000 <= counts.get('LIFT_VALVE_CMD', 0) <= 4001, f'LIFT_VALVE_CMD at the control rate ({counts.get("LIFT_VALVE_CMD", 0)} in 20 s)')


def truth_row(t):
    i = bisect.bisect_left(truth_t, t - 2e-6)  # the log keeps µs; stamps are float seconds
    return truth[i] if i < len(truth) and abs(truth_t[i] - t) < 2e-6 else None


# Signals against truth at the instants both have.
beta_err, spool_err, pairs = [], [], 0
for t, name, s in decoded:
    r = truth_row(t)
    if r is None:
        continue
    if name == 'BLADE_JOINT':  # lift arm angle with the sensor's noise (σ 1 mrad) and 0.1 mrad steps
        beta_err.append(abs(s['BLD_LiftArmAngle'] - float(r['beta'])))
    if name == 'LIFT_VALVE_STATUS':  # the driver reports the spool position it has
        spool_err.append(abs(s['VST_SpoolPosition'] - float(r['spool'])))
check(len(beta_err) > 500 and max(beta_err) < 0.01, f'BLD_LiftArmAngle within 10 mrad of truth beta ({len(beta_err)} samples, max {max(beta_err or [0]):.4f} rad)')
check(len(spool_err) > 500 and max(spool_err) <= 1e-4, f'VST_SpoolPosition == truth spool within 1e-4 ({len(spool_err)} samples)')

# The spool command the plant applies at a truth row is the last LIFT_VALVE_CMD of the cycle
# before (VLV_Enable 0: neutral).
cmds = [(t, s['VLV_SpoolCmd'] if s['VLV_Enable'] >= 1 else 0.0) for t, n, s in decoded if n == 'LIFT_VALVE_CMD']
cmds.sort()
cmd_t = [c[0] for c in cmds]
cmd_err = []
for r in truth:
    j = bisect.bisect_right(cmd_t, float(r['t']) - 0.005 + 2e-6) - 1
    if j >= 0:
        cmd_err.append(abs(cmds[j][1] - float(r['spool_command'])))
check(len(cmd_err) > 800 and max(cmd_err) <= 1e-4, f'VLV_SpoolCmd == the plant\'s spool_command within 1e-4 ({len(cmd_err)} rows, max {max(cmd_err or [1]):.5f})')
# Some command moved the blade (not all neutral).
check(any(abs(c[1]) > 0.05 for c in cmds), 'control commanded the spool')

sys.exit(1 if failures else 0)
