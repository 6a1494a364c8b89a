"""Print the benchmark table: median time, the target named in its issue, and the ratios."""
import json
import sys

TARGETS = {  # benchmark name -> (target in ms, issue)
    "BM_RigExact2000": (0.050, "#3: exact decay sim, 2000 samples <= 50 us"),
    "BM_RigCvode2000": (None, "#3: CVODE decay sim, 2000 samples"),
    "BM_FitDecay2000": (10.0, "#17: one 2000-sample decay fit, default 8 starts <= 10 ms (#4: 50 ms)"),
    "BM_FitDecay2000CompareElements": (None, "#30: the same fit with the element choice (--compare-elements; target <= 10x BM_FitDecay2000)"),
    "BM_FitDecay2000ElementAuto": (None, "#30: the same fit with --element auto (target <= 10x BM_FitDecay2000)"),
    "BM_FitDecay60s1kHz": (None, "#20: a 60 s, 1 kHz decay record (60000 samples, fitted on block means of 3)"),
    "BM_FitDecayProfile2000": (1000.0, "#19: the same fit with profile-likelihood intervals <= 1 s on 2 cores"),
    "BM_FitJointEmptyLateral": (None, "#4: joint fit, 3 empty lateral decays"),
    "BM_FitBatchBundled/1": (None, "#4: batch of all bundled recordings, 1 thread"),
    "BM_FitBatchBundled/2": (None, "#4: batch of all bundled recordings, 2 threads"),
    "BM_Compare200/0": (1000.0, "#15: compare with 200 noise realisations, lat-empty-decay-01 (1800 samples) <= 1 s"),
    "BM_Compare200/1": (1000.0, "#15: the same, lat-empty-decay-03 (5000 samples) <= 1 s"),
    "BM_Compare200/2": (1000.0, "#15: the same, lat-empty-forced-01 <= 1 s"),
    "BM_StudyRanks/1": (None, "#16: a 64-sample study through mpirun -np 1 (wall time)"),
    "BM_StudyRanks/2": (None, "#16: the same study through mpirun -np 2"),
    "BM_WagonRigStandstill10s": (50.0, "#6: 10 s standstill rig run on the whole wagon <= 50 ms"),
    "BM_ContactTableBuild/1/0": (None, "#9: contact table S1002/UIC60, +/-14 mm at 0.1 mm, rigid, 1 thread"),
    "BM_ContactTableBuild/2/0": (None, "#9: contact table, rigid, 2 threads"),
    "BM_ContactTableBuild/1/1": (None, "#13: contact table, elastic two-zone, 1 thread"),
    "BM_ContactTableBuild/2/1": (None, "#13: contact table, elastic two-zone, 2 threads"),
    "BM_WagonRun60s/0/0": (1200.0, "#7: 60 s at 100 km/h, tangent, empty wagon, rigid contact <= 1.2 s (50x real time)"),
    "BM_WagonRun60s/1/0": (None, "#7: the same with a random alignment irregularity, 1.5 mm RMS"),
    "BM_WagonRun60s/0/1": (300.0, "#17: 60 s at 100 km/h, elastic two-zone contact (the default) <= 0.3 s (200x real time)"),
    "BM_WagonRun60s/1/1": (400.0, "#17: the same with the random irregularity <= 0.4 s (150x real time)"),
    "BM_WagonCurve60s": (None, "#32: 60 s at 100 km/h through R = 600 m with 60 m transitions (target: <= 2x BM_WagonRun60s/0/1)"),
    "BM_WagonRun60sSliders2": (None, "#30: the same 60 s tangent run with a two-branch lateral link (target: <= 1.5x BM_WagonRun60s/0/1)"),
    "BM_WagonRun60sIwan": (None, "#45: the same 60 s tangent run with a distributed-slider (iwan) lateral link (target: <= 1.5x BM_WagonRun60s/0/1)"),
    "BM_WagonRun60sOneAtol/0": (None, "#17: 60 s elastic, one atol for positions and velocities (before #17's per-state atol)"),
    "BM_WagonRun60sOneAtol/1": (None, "#17: the same with the random irregularity"),
    "BM_Design50Candidates": (1000.0, "#48: uicfit design over 50 candidate tests, with the plan search <= 1 s"),
}
UNIT = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}

data = json.load(open(sys.argv[1]))
med = {}
for b in data["benchmarks"]:
    if b.get("aggregate_name") == "median":
        name = b["run_name"].replace("/real_time", "")
        med[name] = b["real_time"] * UNIT[b["time_unit"]]

COUNTERS = ("steps", "rhs", "jacobians", "lu_setups", "restarts", "stick_slip", "stops")
counters = {}
for b in data["benchmarks"]:
    if b.get("aggregate_name") == "median":
        c = {k: b[k] for k in COUNTERS if k in b}
        if c:
            counters[b["run_name"].replace("/real_time", "")] = c

print(f"{'benchmark':28} {'median':>12} {'target':>10}  status  what")
for name, (target, what) in TARGETS.items():
    if name not in med:
        continue
    t = med[name]
    status = "" if target is None else ("ok" if t <= target else "MISSED")
    tgt = "" if target is None else f"{target:.3f} ms"
    print(f"{name:28} {t:9.3f} ms {tgt:>10}  {status:6}  {what}")
    if name in counters:  # the integrator's work of one run (#17)
        print(f"{'':28} " + ", ".join(f"{k} {v:.0f}" for k, v in counters[name].items()))
def ratio(a, b, label):
    if a in med and b in med:
        print(f"ratio {label}: {med[a] / med[b]:.3f}")
ratio("BM_RigExact2000", "BM_RigCvode2000", "exact / CVODE")
ratio("BM_StudyRanks/1", "BM_StudyRanks/2", "study 1 rank / 2 ranks (target >= 1.8, #16)")
ratio("BM_ContactTableBuild/1/0", "BM_ContactTableBuild/2/0", "contact table 1 thread / 2 threads")
ratio("BM_ContactTableBuild/2/1", "BM_ContactTableBuild/2/0", "contact table elastic / rigid (after / before #13)")
ratio("BM_WagonRun60s/0/1", "BM_WagonRun60s/0/0", "60 s run elastic / rigid (after / before #13)")
ratio("BM_FitDecay2000CompareElements", "BM_FitDecay2000", "decay fit with / without the element choice (target <= 10, #30)")
ratio("BM_FitDecay2000ElementAuto", "BM_FitDecay2000", "decay fit --element auto / coulomb (target <= 10, #30)")
ratio("BM_WagonCurve60s", "BM_WagonRun60s/0/1", "60 s curve with transitions / tangent (target <= 2, #32)")
ratio("BM_WagonRun60sSliders2", "BM_WagonRun60s/0/1", "60 s run, two-branch / one-branch lateral link (target <= 1.5, #30)")
ratio("BM_WagonRun60sIwan", "BM_WagonRun60s/0/1", "60 s run, distributed-slider / one-branch lateral link (target <= 1.5, #45)")
ratio("BM_FitBatchBundled/1", "BM_FitBatchBundled/2", "batch 1 / 2 threads (target >= 1.8, #17)")
for n in ("BM_WagonRun60s/0/0", "BM_WagonRun60s/1/0", "BM_WagonRun60s/0/1", "BM_WagonRun60s/1/1"):
    if n in med:
        print(f"real-time factor {n}: {60e3 / med[n]:.1f}x (simulated 60 s / wall time)")
