"""rig_calibrate: fit a rig file's structural path and noise to a healthy recording of the rig.

    rig-run bearing_sim rig_calibrate --rig cwru_stand --healthy normal_0_97.mat -o fitted.yaml
        --figure fit.png

How a user brings their own rig: the physics of a fault comes from the bearing model, the
transfer path from their data. Steps:

1. read the healthy record's channel (a file ``bag_convert`` reads, or a bag folder it
   wrote); its speed comes with it;
2. simulate the rig's healthy bearing at that speed with a flat path for the channel's
   position (no modes, no structure-borne or electrical noise; drivetrain lines kept):
   the source at the housing, :func:`bearing_sim.record.simulate_recording`;
3. fit modes, bearing gain and structure-borne noise (:func:`bearing_sim.calibration.fit_path`;
   the electrical noise is held at the sensor's datasheet value) so that the simulated
   PSD matches the real one in the band the rig's stream sees. With ``--noise-path`` the
   modes fitted are the structure-borne noise's own path (the rig file's ``noise_modes``)
   and the path the bearing's vibration takes stays as the rig file has it (``modes``):
   a healthy record shows its bearing only where the bearing stands over the floor;
4. fit the lines locked to the shaft (``--orders``): the healthy record's harmonics
   ``k f_r``, ``k = 1..N``, standing 10 dB over their floor (:func:`bearing_sim.calibration.
   order_lines`), and, given a record of the rig at another speed (``--speed-record``), each
   narrow line whose frequency follows the speed there (:func:`bearing_sim.calibration.
   follows_speed`) as the order ``f / f_r``, no longer a fixed tonal line. The path's order
   lines pass its modes (the bearing's), so each amplitude is the record's line divided by
   ``|T(f)|``, less the rig's drivetrain line at that frequency, at the rig's reference speed;
5. write the rig file with that position's path replaced (``-o``), simulate the healthy
   record again with it, and plot real against simulated (``--figure``).

Bad options and inputs exit 2 with the reason; the fit's numbers go to stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

__all__ = ['main', 'build_parser']


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='rig_calibrate',
        description='Fit the structural path and noise of one sensor position of a rig file to a '
        'healthy recording of the rig; write the fitted rig file and a figure of real vs '
        'simulated spectra (docs/match.md).')
    p.add_argument('--rig', required=True, help='shipped rig name or path to a rig file')
    p.add_argument('--healthy', required=True, metavar='PATH',
                   help='healthy recording of the rig: a file bag_convert reads (.mat, .csv/.wav '
                        '+ .yaml) or a bag folder')
    p.add_argument('-o', '--output', required=True, metavar='YAML',
                   help='fitted rig file to write')
    p.add_argument('--figure', metavar='PNG', help='figure of real vs simulated spectra to write')
    p.add_argument('--channel', default='',
                   help='channel of the recording (and of the rig) to fit; default the '
                   'channel on the monitored bearing')
    p.add_argument('--load', default='', metavar='NAME',
                   help="rig load setting of the recording (e.g. '0 hp'); "
                   'default the rig\'s default')
    p.add_argument('--band', type=float, nargs=2, metavar=('LO', 'HI'),
                   help='fit band [Hz]; default 100 Hz to 0.45 x the rig stream\'s rate (what '
                        'its DAQ passes)')
    p.add_argument('--max-modes', type=int, default=4, help='most modes fitted (default 4)')
    p.add_argument('--duration', type=float, default=5.0, metavar='S',
                   help='simulated source duration [s] (default 5)')
    p.add_argument('--seed', type=int, default=0, help='seed of the simulation (default 0)')
    p.add_argument('--orders', type=int, default=10, metavar='N',
                   help='fit the shaft harmonics 1..N as the path\'s order lines (default 10; '
                   '0: none)')
    p.add_argument('--noise-highpass', action='store_true',
                   help='then fit the corner of a second-order high-pass of the structure-borne '
                   'noise, the path held, on a 1 Hz PSD in 20-500 Hz (a '
                   'record whose floor falls towards low frequencies, under its shaft lines)')
    p.add_argument('--noise-path', action='store_true',
                   help='fit the modes as the structure-borne noise\'s own path (noise_modes) and '
                   'keep the path the bearing\'s vibration takes (modes) as the rig file has it: '
                   'for a record whose bearing lies below its floor (docs/match.md)')
    p.add_argument('--orders-only', action='store_true',
                   help='keep the position\'s path (modes, gains, noise, lines) as the rig file '
                   'has it and fit only its order lines through it (and, with --noise-highpass, '
                   'its noise\'s high-pass corner)')
    p.add_argument('--speed-record', metavar='PATH',
                   help='a record of the rig at another speed (any condition; only the '
                   'frequencies of its lines are used): a narrow line of the healthy record '
                   'that follows the speed there becomes an order line')
    return p


def _read_healthy(p, path: Path, channel: str, want_channel, healthy: bool = True,
                  option: str = '--healthy'):
    """(x [m/s^2], fs [Hz], shaft rpm or None, channel) of the healthy input; p.error on a bad
    one (``healthy`` False: any condition)."""
    from bearing_bag.errors import BagError
    try:
        if path.is_dir():
            from bearing_bag.streams import read_channel
            ch = channel or want_channel(None)
            x, fs, cd = read_channel(path, ch)
            cond = cd.get('condition', '')
            rpm = float(cd['shaft_speed_rpm']) if cd.get('shaft_speed_rpm') else None
        else:
            from bearing_bag.recordings import load_recording
            rec = load_recording(path)
            names = [c for s in rec.streams for c in s.channel_names]
            ch = channel or want_channel(names)
            x, fs = rec.channel(ch)
            cond, rpm = rec.condition, rec.shaft_hz * 60.0
    except (BagError, OSError, ValueError) as exc:
        p.error(f'{option} {path}: {exc}')
    if healthy and cond and cond != 'healthy':
        p.error(f'--healthy {path}: the recording is labelled {cond!r}; calibration needs a '
                'healthy one (the fault physics comes from the model)')
    return x, fs, rpm, ch


def _channel_position(rig, channel: str):
    """(stream, path index) of a rig channel, or None."""
    cfg = rig.config
    for s in cfg.streams:
        if channel in s.channel_names:
            return s, cfg.channel_paths(s)[list(s.channel_names).index(channel)]
    return None


def _simulate(rig, settings, paths):
    from .record import simulate_recording
    rig2 = dataclasses.replace(rig, config=dataclasses.replace(rig.config, paths=tuple(paths)))
    return simulate_recording(rig2, settings)


#: Speed exponent rig_calibrate gives an order line (docs/rig_file.md, ``orders``): 4 for the
#: 1x (unbalance: force ~ w^2, and acceleration ~ w^2 x force through a path far below its modes),
#: 2 for the others (displacement-like excitations: misalignment, run-out, the motor's
#: electromagnetic orders at constant flux).
def order_exponent(order: float) -> float:
    """Speed exponent of an order line fitted by rig_calibrate."""
    return 4.0 if abs(order - 1.0) < 1e-9 else 2.0


def fit_orders(x, fs: float, rpm: float, fit, source_x, n_orders: int, reference_rpm: float,
               speed_record=None, drop_lines: bool = True):
    """The path's order lines from a healthy record and the lines they replace.

    Parameters
    ----------
    x, fs, rpm
        The healthy record [m/s^2], its rate [Hz] and monitored shaft speed [rpm].
    fit : bearing_sim.calibration.PathFit
        The fitted path (its modes give ``|T(f)|``, its ``lines`` the narrow lines).
    source_x : ndarray
        The flat-path simulation of the rig at that speed (its drivetrain lines) [m/s^2].
    n_orders : int
        Harmonics 1..n_orders looked at.
    reference_rpm : float
        The rig's reference shaft speed [rpm]: the amplitudes hold there.
    speed_record : (ndarray, float, float), optional
        Another record of the rig (x [m/s^2], fs [Hz], shaft rpm) for :func:`follows_speed`.

    Returns
    -------
    orders : list of dict
        ``{order, amplitude_m_s2, speed_exponent}`` entries (amplitude at the housing mounting,
        rms, at the reference speed).
    kept_lines : list of (float, float)
        ``fit.lines`` without those that became orders.
    """
    from .calibration import (
        ORDER_BIN_HZ,
        PSD_BIN_HZ,
        follows_speed,
        line_at,
        order_lines,
        record_psd,
    )
    fr = rpm / 60.0
    f, psd = record_psd(x, fs, ORDER_BIN_HZ)
    fs_src, psd_src = record_psd(source_x, fs, ORDER_BIN_HZ)
    found = [(float(k), hz, rms) for k, hz, rms in order_lines(f, psd, fr, n_orders)]
    kept = []
    if speed_record is not None:
        xb, fsb, rpm_b = speed_record
        fb, pb = record_psd(xb, fsb, ORDER_BIN_HZ)          # once: the same for every line
    for lf, lr in fit.lines:
        if any(abs(lf - h) <= PSD_BIN_HZ for _, h, _ in found):
            continue                  # a harmonic found above, seen in the coarse spectrum
        locked = None
        hz, rms, _ = line_at(f, psd, lf, 10.0)
        if speed_record is not None:
            if hz < 0.45 * fsb:
                locked = follows_speed(hz, fb, pb, rpm_b / rpm)
        if locked and all(abs(hz - h) > 2.0 for _, h, _ in found):
            found.append((round(hz / fr, 3), hz, rms))
        else:
            kept.append((lf, lr))
    out = []
    for order, hz, rms in sorted(found):
        t = math.sqrt(float(fit.bearing_transmissibility([hz])[0]))
        _, src, _ = line_at(fs_src, psd_src, hz, 0.005 * hz)
        housing = math.sqrt(max(0.0, (rms / t) ** 2 - src ** 2))
        e = order_exponent(order)
        out.append({'order': order,
                    'amplitude_m_s2': round(housing / (rpm / reference_rpm) ** e, 5),
                    'speed_exponent': e})
    return out, kept


def fitted_document(doc: dict, index: int, fit, model_rate_hz: float, source: str, bearing: str,
                    record_rate_hz: float = 0.0, orders=None) -> dict:
    """The rig file's YAML tree with ``paths[index]`` set from a
    :class:`~bearing_sim.calibration.PathFit`.

    ``bearing`` is the rig bearing the fit simulated (its name in the file): its gain is set, in
    ``bearing_gains`` when the path lists gains per bearing (the others kept), else in
    ``bearing_gain``. The fit's narrow lines become the path's ``lines``, in streams at
    ``record_rate_hz`` [Hz] only (0: any stream); ``orders`` (from :func:`fit_orders`), when
    given, the path's ``orders``.
    """
    from .calibration import white_rms
    out = dict(doc)
    paths = [dict(p) for p in doc['paths']]
    p = paths[index]
    modes = [{'frequency_hz': round(f, 1), 'damping_ratio': round(z, 4),
              'participation': math.floor(q * 1e4) / 1e4}     # their sum stays <= 1
             for f, z, q in zip(fit.modes_hz, fit.damping, fit.participation)]
    if fit.bearing_modes is not None:       # the noise's own path; the bearing's kept
        p['noise_modes'] = modes
    else:                                   # one path for both
        p['modes'] = modes
        p.pop('noise_modes', None)
    if 'bearing_gains' in p:
        p['bearing_gains'] = {**dict(p['bearing_gains'] or {}), bearing: round(fit.gain, 4)}
    else:
        p['bearing_gain'] = round(fit.gain, 4)
    p['structural_noise_m_s2'] = round(white_rms(fit.structural_noise_psd, model_rate_hz), 4)
    if fit.noise_highpass_hz > 0:
        p['structural_noise_highpass_hz'] = round(fit.noise_highpass_hz, 1)
    else:
        p.pop('structural_noise_highpass_hz', None)
    # the record's narrow lines (not structure, not in the fit) as the path's tonal lines, in
    # the record's acquisition only: whether another acquisition of the rig has them is not in
    # this record
    p['lines'] = [{'frequency_hz': round(lf, 1), 'amplitude_m_s2': round(lr, 4),
                   'stream_rate_hz': float(record_rate_hz)} for lf, lr in fit.lines]
    if orders is not None:
        p['orders'] = list(orders)
    p['notes'] = (f'fitted by rig_calibrate to {source} in '
                  f'{fit.band_hz[0]:g}-{fit.band_hz[1]:g} Hz (rms log-PSD error '
                  f'{fit.rms_error_db:.2f} dB)')
    paths[index] = p
    out['paths'] = paths
    return out


def figure(path: Path, f, real, sim, source, fit, title: str) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from .calibration import log_median
    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.semilogy(f, real, lw=0.5, color='0.6', label='real (healthy)')
    ax.semilogy(f, log_median(f, real), lw=1.2, color='k', label='real, running median')
    ax.semilogy(f, log_median(f, sim), lw=1.2, color='tab:red',
                label='simulated with the fitted path, running median')
    ax.semilogy(f, log_median(f, source), lw=0.8, color='tab:blue', ls='--',
                label='source (flat path)')
    for m in fit.modes_hz:
        ax.axvline(m, color='tab:red', ls=':', lw=0.7)
    ax.axvspan(*fit.band_hz, color='tab:green', alpha=0.05, label='fit band')
    ax.set_xlim(0, min(f[-1], 1.2 * fit.band_hz[1]))
    inside = (f >= fit.band_hz[0]) & (f < fit.band_hz[1])
    ax.set_ylim(0.1 * float(log_median(f, real)[inside].min()), 3.0 * float(real[inside].max()))
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel('PSD [(m/s$^2$)$^2$/Hz]')
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(args=None) -> int:
    p = build_parser()
    a = p.parse_args(sys.argv[1:] if args is None else args)
    import yaml

    from bearing_common.units import rad_s_to_rpm

    from .calibration import (
        PathFit,
        fit_noise_highpass,
        fit_path,
        flat_path,
        narrow_lines,
        record_psd,
        white_psd,
    )
    from .record import RecordSettings
    from .rig.errors import RigConfigError, RigFileError
    from .rig.rig_file import load_rig
    from .rig.sensors import white_noise_rms
    if a.orders < 0:
        p.error(f'--orders {a.orders}: give 0 (no order lines) or more')
    if a.noise_path and a.orders_only:
        p.error('--noise-path fits the noise\'s modes and --orders-only keeps every mode: give '
                'one of them')
    if a.max_modes < 1:
        p.error(f'--max-modes {a.max_modes}: give at least 1')
    if not (math.isfinite(a.duration) and a.duration >= 1.0):
        p.error(f'--duration {a.duration:g}: give at least 1 s (the PSD averages 10 Hz bins '
                'over it)')
    try:
        rig = load_rig(a.rig)
    except RigFileError as exc:
        p.error(str(exc))
    healthy = Path(a.healthy)
    if not healthy.exists():
        p.error(f'--healthy {healthy}: no such file or bag folder')

    def want_channel(names):
        on = [c for c, b in rig.channel_bearings().items() if b == rig.monitored.catalog]
        cands = [c for c in on if names is None or c in names]
        if not cands:
            p.error(f'the recording has no channel of rig {rig.name} on its monitored bearing '
                    f'({", ".join(on)}); give --channel NAME')
        return cands[0]

    x, fs, rpm, channel = _read_healthy(p, healthy, a.channel, want_channel)
    pos = _channel_position(rig, channel)
    if pos is None:
        p.error(f'--channel {channel}: rig {rig.name} has no such channel; its channels: '
                + ', '.join(c for s in rig.config.streams for c in s.channel_names))
    stream, index = pos
    try:
        setting = rig.load(a.load)
    except ValueError as exc:
        p.error(str(exc))
    motor_rpm = rpm * rig.config.gearbox.motor_ratio if rpm else setting.motor_speed_rpm
    band = tuple(a.band) if a.band else (100.0, 0.45 * min(stream.rate_hz, fs))
    if not (0 <= band[0] < band[1] <= 0.5 * fs):
        p.error(f'--band {band[0]:g} {band[1]:g}: give 0 <= LO < HI <= fs/2 = {0.5 * fs:g} Hz of '
                'the recording')
    old = rig.config.paths[index]
    paths = list(rig.config.paths)
    paths[index] = flat_path(old)
    s = RecordSettings(condition='healthy', load=setting.name, duration_s=a.duration, seed=a.seed,
                       rates_hz={stream.sensor_id: fs}, motor_speed_rpm=motor_rpm,
                       sensor_noise=False)
    try:
        src_rec = _simulate(rig, s, paths)
    except (RigConfigError, ValueError) as exc:
        p.error(f'cannot simulate rig {rig.name} at the recording\'s rate {fs:g} Hz: {exc}')
    xs, _ = src_rec.channel(channel)
    f, real = record_psd(x, fs)
    _, source = record_psd(xs, fs)
    if real.size != source.size:
        p.error('internal: real and simulated spectra differ in length')
    ne = white_psd(white_noise_rms(stream.model, fs), fs)
    if a.orders_only:
        if not (a.orders or a.speed_record or a.noise_highpass):
            p.error('--orders-only with --orders 0, no --speed-record and no --noise-highpass '
                    'fits nothing')
        own = old.noise_modes is not None       # then the fitted modes are the noise's
        fitted_modes = (old.noise_mode_columns() if own
                        else (old.modes_hz, old.damping, old.participation))
        fit = PathFit(*(list(v) for v in fitted_modes),
                      old.bearing_gain, white_psd(old.structural_noise_m_s2,
                                                  rig.config.model_rate_hz),
                      ne, band, lines=narrow_lines(f, real, band_hz=band),
                      noise_highpass_hz=old.structural_noise_highpass_hz,
                      bearing_modes=((old.modes_hz, old.damping, old.participation) if own
                                     else None))
    try:
        if not a.orders_only:
            fit = fit_path(f, real, source, band, max_modes=a.max_modes, electrical_noise_psd=ne,
                           bearing_modes=((old.modes_hz, old.damping, old.participation)
                                          if a.noise_path else None))
        if a.noise_highpass:
            f1, real1 = record_psd(x, fs, 1.0)
            _, src1 = record_psd(xs, fs, 1.0)
            fit.noise_highpass_hz = fit_noise_highpass(f1, real1, src1, fit, (20.0, 500.0))
    except ValueError as exc:
        p.error(f'fit: {exc}')
    speed_record = None
    if a.speed_record:
        sp = Path(a.speed_record)
        if not sp.exists():
            p.error(f'--speed-record {sp}: no such file or bag folder')
        xb, fsb, rpm_b, _ = _read_healthy(p, sp, channel, want_channel, healthy=False,
                                          option='--speed-record')
        if not (rpm and rpm_b) or abs(rpm_b / rpm - 1.0) < 0.005:
            p.error(f'--speed-record {sp}: its speed ({rpm_b} rpm) must be stated and differ '
                    f'from the healthy record\'s ({rpm} rpm) by 0.5 % at least to tell a line '
                    'that follows the speed from one that stays')
        speed_record = (xb, fsb, rpm_b)
    orders = None
    ref_rpm = rad_s_to_rpm(rig.config.reference_speed_rad_s)
    if a.orders or speed_record:
        shaft_rpm = rpm if rpm else rig.shaft_speed_rpm(setting.name)
        orders, kept = fit_orders(x, fs, shaft_rpm, fit, xs, a.orders, ref_rpm, speed_record)
        fit.lines = kept
    doc = yaml.safe_load(Path(rig.source).read_text())
    if a.orders_only:
        doc['paths'] = [dict(q) for q in doc['paths']]
        doc['paths'][index]['orders'] = orders
        if a.noise_highpass:
            doc['paths'][index]['structural_noise_highpass_hz'] = round(fit.noise_highpass_hz, 1)
    else:
        doc = fitted_document(doc, index, fit, rig.config.model_rate_hz, healthy.name,
                              rig.monitored.name, fs, orders)
    out = Path(a.output)
    header = (f'# {rig.name}: paths[{index}] ({old.name}) fitted by rig_calibrate to '
              f'{healthy.name} ({channel}, {fs:g} Hz, {motor_rpm:.0f} rpm motor); the rest as in '
              f'{Path(rig.source).name}.\n')
    out.write_text(header + yaml.safe_dump(doc, sort_keys=False, width=110))
    if a.orders_only:
        print(f'fitted the order lines of paths[{index}] ({old.name}) of rig {rig.name} to '
              f'{healthy} ({channel}, {fs:g} Hz) through its path as the rig file has it'
              + (f'; structure-borne noise high-passed at {fit.noise_highpass_hz:.1f} Hz'
                 if a.noise_highpass else ''))
    else:
        _print_fit(doc, index, old, rig, healthy, channel, fs, band, fit, stream)
    for o in orders or []:
        print(f'  order {o["order"]:g}: {o["amplitude_m_s2"]:.4g} m/s^2 rms at the housing at '
              f'{ref_rpm:g} rpm, x (speed / reference)^{o["speed_exponent"]:g}')
    print(f'wrote {out}')
    if a.figure:
        fitted = load_rig(str(out))
        s_fit = dataclasses.replace(s, sensor_noise=True)
        xf, _ = _simulate(fitted, s_fit, fitted.config.paths).channel(channel)
        _, sim = record_psd(xf, fs)
        figure(Path(a.figure), f, real, sim, source, fit,
               f'{rig.name} {channel}: {healthy.name} (real) vs simulated with the fitted path')
        print(f'wrote {a.figure}')
    return 0


def _print_fit(doc, index, old, rig, healthy, channel, fs, band, fit, stream):
    print(f'fitted paths[{index}] ({old.name}) of rig {rig.name} to {healthy} ({channel}, '
          f'{fs:g} Hz) in {band[0]:g}-{band[1]:g} Hz: rms log-PSD error {fit.rms_error_db:.2f} dB')
    what = 'noise mode' if fit.bearing_modes is not None else 'mode'
    for m, z, q in zip(fit.modes_hz, fit.damping, fit.participation):
        print(f'  {what} {m:8.1f} Hz  damping {z:.4f}  participation {q:.4f}')
    if fit.bearing_modes is not None:
        print(f'  the bearing\'s path held as {Path(rig.source).name} has it: modes '
              + (', '.join(f'{m:g} Hz' for m in fit.bearing_modes[0]) or 'none (T = 1)'))
    ns = doc['paths'][index]['structural_noise_m_s2']
    print(f'  bearing gain {fit.gain:.4f}; structure-borne noise {ns:g} m/s^2 rms at '
          f'{rig.config.model_rate_hz:g} Hz; '
          f'electrical noise held at the {stream.model.name} datasheet value'
          + (f'; structure-borne noise high-passed at {fit.noise_highpass_hz:.1f} Hz'
             if fit.noise_highpass_hz > 0 else ''))
    if fit.lines:
        print('  narrow lines of the real record (not structure, not fitted): '
              + ', '.join(f'{lf:.0f} Hz {lr:.3g} m/s^2' for lf, lr in fit.lines))


if __name__ == '__main__':
    sys.exit(main())
