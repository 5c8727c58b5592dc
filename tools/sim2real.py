#!/usr/bin/env python3
"""`make sim2real`: a classifier trained only on simulated CWRU-stand records, tested on the real
ones.

1. The shipped matrix ``bearing_sim/config/datasets/cwru_stand.yaml`` (its paths randomised
   per case) is simulated with ``simulate_dataset``'s library into
   ``build/sim2real/cwru_stand`` (resumed: a second run simulates nothing).
2. Each bag's drive-end channel is cut into 1 s windows and turned into features by
   :mod:`bearing_diag.dsp.features` (dimensionless time statistics, the pre-whitened squared
   envelope spectrum in shaft orders on a fixed order grid, and the fault-line features of the
   drive-end bearing's fault orders), with the speed the bag states.
3. A scikit-learn random forest (fixed hyper-parameters, chosen before any real window was
   looked at; class weights balanced) is trained on the simulated windows, labelled with
   the bag's condition (healthy / inner_race / outer_race / ball), except the outer-race
   cases with the defect outside the load zone (:func:`defect_loaded`).
4. The 1 s windows of the real CWRU records in ``../shared/data/real/cwru`` (drive-end channel,
   :func:`bearing_bag.recordings.load_cwru`, speed from the record's RPM) are classified:
   accuracy and confusion matrix. No real window is used in training or in any choice.
5. Reference: the same classifier trained on real windows, 2-fold cross-validated by time
   (train on the first half of every record, test on the second half, and the other way
   round). Leaving whole records out cannot work here: three of the four classes have one
   real record each.
6. In-domain check: trained on simulated seeds 0-1, tested on seed 2.
7. Diagnosis: the forest's most important features with their per-class medians, simulated
   and real, and the kurtosis and rms of every simulated fault label.

Outputs: reports/sim2real.json and .md; the model ``build/sim2real/model.joblib`` with
``model.json`` (its feature names, classes, training manifest with sha256 per bag, versions,
the model file's sha256). ``--classify FILE...`` applies a saved model to other records
(CWRU ``.mat`` files or bags).

Usage: python tools/sim2real.py [--workers N] [--out DIR] [--reports DIR] [--classify FILE ...]
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

REAL = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru'
CLASSES = ('healthy', 'inner_race', 'outer_race', 'ball')
CHANNEL = 'drive_end'
WINDOW_S = 1.0
#: The classifier, fixed before any real window was classified.
FOREST = dict(n_estimators=300, min_samples_leaf=2, class_weight='balanced', random_state=0,
              n_jobs=1)
#: The drive-end bearing of the CWRU stand, simulated and real: its fault orders place the
#: fault-line features.
BEARING = 'SKF_6205_2RS'
#: Largest angle of a loaded outer-race defect from the load zone's centre [deg]. A radially
#: loaded deep-groove bearing with zero or positive clearance carries its load on at most
#: half the circumference (load-zone factor epsilon <= 0.5: +-90 deg; Harris & Kotzalas,
#: Rolling Bearing Analysis, 5th ed., vol. 1, ch. 7): a defect at 90 deg or more from the
#: centre is passed by unloaded balls, and the model gives it no impacts.
LOAD_ZONE_HALF_ANGLE_DEG = 90.0


def forest():
    from sklearn.ensemble import RandomForestClassifier
    return RandomForestClassifier(**FOREST)


def bag_channel(bag, channel: str = CHANNEL):
    """(samples [m/s^2], sample rate [Hz], shaft speed [Hz], condition) of one channel of a bag."""
    from bearing_bag.convert import typestore
    from bearing_bag.reader import BagReader
    r = BagReader(bag)
    cd = r.custom_data
    ts = typestore()
    parts, fs = [], None
    for m in r.messages():
        if m.type.replace('/msg/', '/') != 'bearing_msgs/AccelerometerBlock':
            continue
        b = ts.deserialize_cdr(m.data, 'bearing_msgs/msg/AccelerometerBlock')
        names = list(b.channel_names)
        if channel not in names:
            continue
        data = np.asarray(b.data, dtype=np.float64).reshape(len(names), int(b.num_samples))
        parts.append((int(b.first_sample_index), data[names.index(channel)]))
        fs = float(b.sample_rate_hz)
    if not parts:
        raise ValueError(f'{bag}: no {channel} channel in its accelerometer blocks')
    parts.sort(key=lambda p: p[0])
    return (np.concatenate([p[1] for p in parts]), fs,
            float(cd['shaft_speed_rad_s']) / (2 * np.pi), cd.get('condition', ''))


def real_record(path):
    """(samples, fs, shaft Hz, condition) of the drive-end channel of a CWRU file."""
    from bearing_bag.recordings import load_cwru
    rec = load_cwru(path)
    st = rec.streams[0]
    return (st.data_m_s2[st.channel_names.index(CHANNEL)], st.sample_rate_hz, rec.shaft_hz,
            rec.condition)


def fault_orders():
    from bearing_common.catalog import load_bearing
    return load_bearing(BEARING).fault_orders()


def features_of(x, fs, shaft_hz):
    """Feature rows of a record's 1 s windows, the fault-line features and band shares
    included."""
    from bearing_diag.dsp.features import record_windows
    return record_windows(x, fs, shaft_hz, WINDOW_S, fault_orders=fault_orders(), bands=True)[0]


def defect_loaded(row, load_zone_clock: float = 6.0) -> bool:
    """Whether a simulated case's defect can show: every case but an outer-race defect at
    :data:`LOAD_ZONE_HALF_ANGLE_DEG` or more from the load zone's centre (clock positions,
    30 deg an hour)."""
    if row['condition'] != 'outer_race' or row.get('defect_clock', '') == '':
        return True
    d = abs(float(row['defect_clock']) - load_zone_clock) % 12.0
    return min(d, 12.0 - d) * 30.0 < LOAD_ZONE_HALF_ANGLE_DEG - 1e-9


def simulate(out: Path, workers):
    from bearing_sim.dataset import MatrixError, expand, load_matrix, run_dataset
    m = load_matrix('cwru_stand')
    cases = expand(m)
    t = time.perf_counter()

    def show(p):
        if p.done == p.total or p.done % 16 == 0:
            print(f'sim2real: simulate_dataset {p.line()}', file=sys.stderr, flush=True)
    try:
        res = run_dataset(cases, out, workers=workers, progress=show)
    except MatrixError as exc:         # the matrix or the rig file changed since: a stale cache
        print(f'sim2real: {exc}; simulating the set again', file=sys.stderr)
        shutil.rmtree(out)
        res = run_dataset(cases, out, workers=workers, progress=show)
    bad = [r.error for r in res if r.error]
    if bad:
        raise SystemExit('sim2real: simulation failed: ' + '; '.join(bad[:3]))
    return m, res, time.perf_counter() - t


def confusion(truth, pred):
    idx = {c: i for i, c in enumerate(CLASSES)}
    cm = np.zeros((len(CLASSES), len(CLASSES)), dtype=int)
    for t, p in zip(truth, pred):
        cm[idx[t], idx[p]] += 1
    return cm


def _cm_md(cm, title):
    lines = [f'{title} (rows: truth, columns: predicted, counts of 1 s windows)', '',
             '| truth \\ predicted | ' + ' | '.join(CLASSES) + ' |',
             '|---' * (len(CLASSES) + 1) + '|']
    for c, row in zip(CLASSES, cm):
        if row.sum():
            lines.append(f'| {c} | ' + ' | '.join(str(v) for v in row) + ' |')
    return lines


def sha256_file(p):
    h = hashlib.sha256()
    with open(p, 'rb') as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b''):
            h.update(chunk)
    return h.hexdigest()


def run(out: Path = ROOT / 'build' / 'sim2real', reports: Path = ROOT / 'reports',
        workers=None) -> dict:
    try:
        import joblib
        import sklearn
    except ImportError as exc:
        raise SystemExit(f'sim2real: {exc}; run it as make sim2real (which installs the '
                         'benchmark extras) or pip install -r requirements-bench.txt') from None

    from bearing_diag.dsp.features import (
        ANALYSIS_RATE_HZ,
        BAND_EDGES_HZ,
        BAND_SEGMENT,
        ORDER_EDGES,
        feature_names,
    )
    t_all = time.perf_counter()
    data = out / 'cwru_stand'
    m, res, t_sim = simulate(data, workers)
    rows = [r.row for r in res]
    # simulated windows
    t = time.perf_counter()
    Xs, ys, seed_idx, like_real, loaded, label = [], [], [], [], [], []
    level_db = {}                      # fault label -> rms of each record less its randomised
                                       # noise floor [dB re 1 m/s^2]
    for r in rows:
        x, fs, shaft, cond = bag_channel(data / r['file'])
        f = features_of(x, fs, shaft)
        Xs.append(f)
        ys += [cond] * len(f)
        seed_idx += [int(r['seed_index'])] * len(f)
        like_real += [r['fault_label'] in ('normal', 'IR007', 'OR007@6', 'B007')
                      and r['load'] in ('0 hp', '1 hp')] \
            * len(f)
        loaded += [defect_loaded(r)] * len(f)
        label += [r['fault_label']] * len(f)
        level_db[r['fault_label']] = level_db.get(r['fault_label'], []) + [
            20 * np.log10(float(np.std(x))) - float(r.get('noise_floor_db') or 0.0)]
    Xs, ys, seed_idx, like_real, loaded, label = (
        np.vstack(Xs), np.array(ys), np.array(seed_idx), np.array(like_real), np.array(loaded),
        np.array(label))
    # real windows
    real = []
    for p in sorted(REAL.glob('*.mat')):
        x, fs, shaft, cond = real_record(p)
        f = features_of(x, fs, shaft)
        real.append((p.name, cond, f))
    t_feat = time.perf_counter() - t
    Xr = np.vstack([f for _, _, f in real])
    yr = np.array([c for _, c, f in real for _ in range(len(f))])
    rec_of = np.array([n for n, _, f in real for _ in range(len(f))])
    # 1. trained on simulation only, tested on every real window
    t = time.perf_counter()
    clf = forest().fit(Xs[loaded], ys[loaded])
    t_fit = time.perf_counter() - t
    pred = clf.predict(Xr)
    acc = float(np.mean(pred == yr))
    cm = confusion(yr, pred)
    per_record = {n: {'truth': c, 'windows': int(len(f)),
                      'correct': int(np.sum(pred[rec_of == n] == c)),
                      'predicted': {k: int(np.sum(pred[rec_of == n] == k)) for k in CLASSES}}
                  for n, c, f in real}
    # 1b. the same, on the features as the issue names them only (time statistics and the SES
    # on a fixed order grid: the forest has to learn where the lines are), without the
    # fault-line features, which tell it where to look
    every = feature_names(fault_lines=True, bands=True)
    grid = np.array([n in set(feature_names()) for n in every])
    pred_grid = forest().fit(Xs[loaded][:, grid], ys[loaded]).predict(Xr[:, grid])
    acc_grid = float(np.mean(pred_grid == yr))
    cm_grid = confusion(yr, pred_grid)
    # 2. in-domain: simulated seeds 0-1 -> seed 2
    hold = seed_idx == seed_idx.max()
    sim_pred = forest().fit(Xs[~hold & loaded], ys[~hold & loaded]).predict(Xs[hold & loaded])
    sim_acc = float(np.mean(sim_pred == ys[hold & loaded]))
    # 1c. and without the band shares (time statistics, order grid, fault lines), on the real
    # windows and in-domain
    nb = np.array([n in set(feature_names(fault_lines=True)) for n in every])
    acc_nb = float(np.mean(forest().fit(Xs[loaded][:, nb], ys[loaded]).predict(Xr[:, nb]) == yr))
    sim_acc_nb = float(np.mean(
        forest().fit(Xs[~hold & loaded][:, nb], ys[~hold & loaded])
        .predict(Xs[hold & loaded][:, nb]) == ys[hold & loaded]))
    # 3. reference: trained on real windows, 2-fold by time within every record
    first = np.zeros(len(yr), dtype=bool)
    for n, _, _f in real:
        k = np.flatnonzero(rec_of == n)
        first[k[:len(k) // 2]] = True
    ref_pred = np.empty(len(yr), dtype=object)
    for train in (first, ~first):
        ref_pred[~train] = forest().fit(Xr[train], yr[train]).predict(Xr[~train])
    ref_acc = float(np.mean(ref_pred == yr))
    ref_cm = confusion(yr, ref_pred)
    # the model and its training set
    out.mkdir(parents=True, exist_ok=True)
    model = out / 'model.joblib'
    joblib.dump(clf, model)
    shutil.copyfile(data / 'manifest.csv', out / 'model_training_manifest.csv')
    meta = {'format': 'joblib (scikit-learn persistence; loading runs pickle: load only files '
                      'you trust)',
            'model_sha256': sha256_file(model),
            'classifier': 'sklearn.ensemble.RandomForestClassifier',
            'params': FOREST, 'classes': list(clf.classes_),
            'feature_names': feature_names(fault_lines=True, bands=True),
            'features': {'module': 'bearing_diag.dsp.features', 'window_s': WINDOW_S,
                         'channel': CHANNEL, 'analysis_rate_hz': ANALYSIS_RATE_HZ,
                         'order_edges': ORDER_EDGES.tolist(),
                         'band_edges_hz': BAND_EDGES_HZ.tolist(),
                         'band_welch_segment': BAND_SEGMENT, 'bearing': BEARING,
                         'fault_orders': fault_orders()},
            'training_matrix': m.source, 'training_windows': int(loaded.sum()),
            'training_rule': 'every case but outer-race defects at >= '
                             f'{LOAD_ZONE_HALF_ANGLE_DEG:g} deg from the load zone centre',
            'training_manifest': 'model_training_manifest.csv',
            'versions': {'sklearn': sklearn.__version__, 'numpy': np.__version__,
                         'python': sys.version.split()[0]}}
    (out / 'model.json').write_text(json.dumps(meta, indent=1) + '\n')
    gap = domain_gap(Xs[like_real], ys[like_real], Xr, yr)
    diagnosis = diagnose(clf, Xs[like_real], ys[like_real], Xr, yr, Xs, label, loaded,
                         level_db)
    result = {
        'sim2real_accuracy': round(acc, 4),
        'sim2real_confusion': {'classes': list(CLASSES), 'counts': cm.tolist()},
        'sim2real_accuracy_order_grid_only': round(acc_grid, 4),
        'sim2real_accuracy_without_band_shares': round(acc_nb, 4),
        'sim2real_in_domain_accuracy_without_band_shares': round(sim_acc_nb, 4),
        'sim2real_confusion_order_grid_only': {'classes': list(CLASSES),
                                               'counts': cm_grid.tolist()},
        'sim2real_real_windows': int(len(yr)),
        'sim2real_sim_windows': int(loaded.sum()),
        'sim2real_sim_windows_unloaded_defect': int((~loaded).sum()),
        'sim2real_sim_cases': len(rows),
        'sim2real_in_domain_accuracy': round(sim_acc, 4),
        'sim2real_real_trained_accuracy': round(ref_acc, 4),
        'sim2real_real_trained_confusion': {'classes': list(CLASSES), 'counts': ref_cm.tolist()},
        'sim2real_per_record': per_record,
        'sim2real_domain_gap': gap,
        'sim2real_diagnosis': diagnosis,
        'sim2real_wall_s': {'simulate': round(t_sim, 1), 'features': round(t_feat, 1),
                            'fit': round(t_fit, 1),
                            'total': round(time.perf_counter() - t_all, 1)},
        'sim2real_matrix': (str(Path(m.source).relative_to(ROOT))
                            if Path(m.source).is_relative_to(ROOT) else m.source),
        'sim2real_model': {k: meta[k] for k in ('classifier', 'params', 'model_sha256', 'format')},
    }
    reports.mkdir(parents=True, exist_ok=True)
    (reports / 'sim2real.json').write_text(json.dumps(result, indent=1) + '\n')
    (reports / 'sim2real.md').write_text(report_md(result, m) + '\n')
    return result


def domain_gap(Xs, ys, Xr, yr) -> dict:
    """Per class, simulated (the real records' cases: 0.007 in, OR @6, 0-1 hp) vs real: median
    kurtosis and median SES modulation depth at the class's fault order (healthy: the largest of
    the three), the two features that separate the classes most plainly."""
    from bearing_common.catalog import load_bearing
    from bearing_diag.dsp.features import ORDER_EDGES, TIME_FEATURES
    fo = load_bearing('SKF_6205_2RS').fault_orders()
    order = {'outer_race': [fo['BPFO']], 'inner_race': [fo['BPFI']], 'ball': [2 * fo['BSF']]}
    order['healthy'] = order['outer_race'] + order['inner_race'] + order['ball']
    cells = {c: [
        int(np.searchsorted(ORDER_EDGES, o, side='right') - 1) + len(TIME_FEATURES) for o in v]
             for c, v in order.items()}
    out = {}
    for c in CLASSES:
        row = {}
        for name, X, y in (('sim', Xs, ys), ('real', Xr, yr)):
            k = X[y == c]
            row[f'{name}_kurtosis'] = round(float(np.median(k[:, 0])), 2) if len(k) else None
            row[f'{name}_fault_order_depth'] = round(
                float(np.median(10 ** k[:, cells[c]].max(axis=1))), 3) \
                if len(k) else None
        out[c] = row
    return out


def diagnose(clf, Xs, ys, Xr, yr, X_all, label, loaded, level_db, top: int = 10) -> dict:
    """What the forest goes by, and where the simulated and real windows part.

    ``Xs, ys``: the simulated windows of the cases matching the real records; ``X_all``,
    ``label``: every simulated window with its fault label. Returns the ``top`` features by
    impurity importance with their per-class medians, simulated and real, and per simulated
    fault label the median kurtosis and the records' rms relative to the healthy cases' [dB]
    (``level_db``: fault label -> rms of each record less its randomised noise-floor draw
    [dB]), which shows the cases that carry no fault signature.
    """
    from bearing_diag.dsp.features import feature_names
    names = feature_names(fault_lines=True, bands=True)
    imp = clf.feature_importances_
    feats = []
    for i in np.argsort(imp)[::-1][:top]:
        row = {'feature': names[i], 'importance': round(float(imp[i]), 4)}
        for c in CLASSES:
            for tag, X, y in (('sim', Xs, ys), ('real', Xr, yr)):
                k = X[y == c, i]
                row[f'{c}_{tag}'] = round(float(np.median(k)), 2) if len(k) else None
        feats.append(row)
    per_label = {}
    ref = float(np.median(level_db['normal']))
    for lab in sorted(set(label)):
        k = label == lab
        per_label[lab] = {'kurtosis': round(float(np.median(X_all[k, 0])), 2),
                          'rms_re_healthy_db': round(float(np.median(level_db[lab])) - ref, 1),
                          'trained_on': bool(loaded[k].all())}
    return {'top_features': feats, 'per_label': per_label}


def report_md(r: dict, m) -> str:
    cm = np.array(r['sim2real_confusion']['counts'])
    ref = np.array(r['sim2real_real_trained_confusion']['counts'])
    L = ['# Sim-to-real: trained on simulated CWRU-stand records only, tested on the real ones',
         '', 'Generated by `make sim2real` (tools/sim2real.py); method in docs/datasets.md '
         '"Sim-to-real".', '',
         f'- training set: `{r["sim2real_matrix"]}`, {r["sim2real_sim_cases"]} simulated records '
         f'({m.model_mode} model, {m.duration_s:g} s each), {r["sim2real_sim_windows"]} windows '
         'of 1 s', f'- test set: the {len(r["sim2real_per_record"])} real CWRU records in '
         f'../shared/data/real/cwru, {r["sim2real_real_windows"]} windows of 1 s (drive-end '
         'channel)', f'- classifier: random forest, {json.dumps(FOREST)}', '',
         f'**Accuracy on real windows (never seen in training): {r["sim2real_accuracy"]:.3f}** '
         '(goal 0.9)', '', *_cm_md(cm, 'Confusion, trained on simulation'), '',
         '| real record | truth | windows | right | predicted |', '|---|---|---|---|---|']
    for n, v in r['sim2real_per_record'].items():
        L.append(f'| {n} | {v["truth"]} | {v["windows"]} | {v["correct"]} | '
                 + ', '.join(f'{k} {c}' for k, c in v['predicted'].items() if c) + ' |')
    grid = r.get('sim2real_accuracy_order_grid_only')
    if grid is not None:
        L += ['', 'The same forest on the time statistics and the order-grid SES only (no '
              'fault-line features: it has to learn where the lines are): '
              f'**{grid:.3f}**', '',
              *_cm_md(np.array(r['sim2real_confusion_order_grid_only']['counts']),
                      'Confusion, order-grid features only, trained on simulation')]
    nb = r.get('sim2real_accuracy_without_band_shares')
    if nb is not None:
        L += ['', 'Without the band shares (time statistics, order-grid SES and fault lines): '
              f'**{nb:.3f}** on the real windows, in-domain '
              f'{r["sim2real_in_domain_accuracy_without_band_shares"]:.3f}: the ball pit off its '
              'rolling track is, in every dimensionless feature but the spectrum\'s shape, the '
              'healthy bearing.']
    L += ['',
          'Reference, the same classifier trained on real windows (2-fold by time: first half '
          'of every record / second half, and the other way round): '
          f'**{r["sim2real_real_trained_accuracy"]:.3f}**', '',
          *_cm_md(ref, 'Confusion, trained on real windows'), '',
          f'In-domain check, trained on simulated seeds 0-1 and tested on seed 2: '
          f'{r["sim2real_in_domain_accuracy"]:.3f}.', '',
          'Domain gap: medians over the windows of the simulated cases that match the real '
          'records (0.007 in, outer race @6, 0-1 hp) and over the real windows. Kurtosis of the '
          'window (3 = Gaussian) and the pre-whitened SES modulation depth in the cell of the '
          'fault order (BPFO, BPFI, 2xBSF; healthy: the largest of the three) [-]:', '',
          '| class | kurtosis sim | kurtosis real | fault-order depth sim | fault-order depth '
          'real |', '|---|---|---|---|---|',
          *[f'| {c} | {g["sim_kurtosis"]} | {g["real_kurtosis"]} | {g["sim_fault_order_depth"]} | '
            f'{g["real_fault_order_depth"]} |' for c, g in r['sim2real_domain_gap'].items()], '',
          *diagnosis_md(r['sim2real_diagnosis']), '',
          'Wall time [s]: ' + ', '.join(f'{k} {v}' for k, v in r['sim2real_wall_s'].items()) + '.']
    return '\n'.join(L)


def diagnosis_md(d: dict) -> list:
    short = {'healthy': 'H', 'inner_race': 'IR', 'outer_race': 'OR', 'ball': 'B'}
    L = ['## Diagnosis', '',
         'Simulated records by fault label: median kurtosis of the 1 s windows and the rms of '
         'the drive-end channel relative to the healthy records, each record\'s randomised '
         'noise-floor draw taken off [dB]. Outer-race defects at '
         f'{LOAD_ZONE_HALF_ANGLE_DEG:g} deg or more from the load zone (3 and 12 o\'clock) are '
         'passed by unloaded balls: the model gives them no impacts, so their records are '
         'healthy records labelled outer race. Trained on them, a forest calls every window '
         'without a fault signature outer race (the outer race has '
         f'{sum(not v["trained_on"] for v in d["per_label"].values())} such fault labels to the '
         'healthy class\'s 1, at every load and seed); they stay in the data set and are left '
         'out of the training (column "trained").', '',
         '| fault label | kurtosis | rms re healthy [dB] | trained |', '|---|---|---|---|',
         *[f'| {k} | {v["kurtosis"]} | {v["rms_re_healthy_db"]:+.1f} | '
           f'{"yes" if v["trained_on"] else "no"} |' for k, v in d['per_label'].items()], '',
         'The forest\'s ten most important features (impurity importance) and their medians '
         'per class, simulated (the cases matching the real records) / real:', '',
         '| feature | importance | ' + ' | '.join(f'{short[c]} sim / real' for c in CLASSES)
         + ' |', '|---' * (len(CLASSES) + 2) + '|']
    for f in d['top_features']:
        L.append(f'| {f["feature"]} | {f["importance"]:.3f} | ' + ' | '.join(
            f'{f[c + "_sim"]} / {f[c + "_real"]}' for c in CLASSES) + ' |')
    return L


def classify(files, out: Path) -> int:
    import joblib
    meta = json.loads((out / 'model.json').read_text())
    if sha256_file(out / 'model.joblib') != meta['model_sha256']:
        print(f'sim2real: {out / "model.joblib"} does not match the sha256 in model.json',
              file=sys.stderr)
        return 2
    clf = joblib.load(out / 'model.joblib')
    for f in files:
        p = Path(f)
        x, fs, shaft, cond = bag_channel(p) if p.is_dir() else real_record(p)
        pred = clf.predict(features_of(x, fs, shaft))
        counts = {k: int(np.sum(pred == k)) for k in meta['classes']}
        print(f'{p.name}: label {cond or "?"}; windows ' + ', '.join(f'{k} {v}' for k,
                                                                     v in counts.items() if v))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--workers', type=int, help='local simulation processes (default every core)')
    ap.add_argument('--out', type=Path, default=ROOT / 'build' / 'sim2real',
                    help='data set and model folder')
    ap.add_argument('--reports', type=Path, default=ROOT / 'reports')
    ap.add_argument('--classify', nargs='+', metavar='FILE',
                    help='classify these records (CWRU .mat or bags) '
                    'with the saved model and exit')
    a = ap.parse_args(argv)
    if a.classify:
        return classify(a.classify, a.out)
    os.environ.setdefault('PYTHONHASHSEED', '0')
    r = run(a.out, a.reports, a.workers)
    print(f'sim2real: accuracy on {r["sim2real_real_windows"]} real windows '
          f'{r["sim2real_accuracy"]:.3f} (trained on {r["sim2real_sim_windows"]} simulated '
          f'windows only); trained on real windows {r["sim2real_real_trained_accuracy"]:.3f}; '
          'reports/sim2real.md')
    return 0


if __name__ == '__main__':
    sys.exit(main())
