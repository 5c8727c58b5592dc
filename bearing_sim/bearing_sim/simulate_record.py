"""simulate_record: a simulated recording of a rig, written as a bag folder, in one command (no
DDS).

    rig-run bearing_sim simulate_record --rig cwru_stand --condition outer_race
        --defect-size-in 0.007 --defect-clock 6 --load-hp 0 --duration 10 -o DIR

Runs the library path of the ``simulation`` node (:func:`bearing_sim.record.simulate_recording`)
at the constant speed of the rig's load setting and writes ``DIR`` with
:func:`bearing_bag.convert.recording_to_bag`: the layout, topics, channel names and units
``bag_convert`` writes for a real recording of that rig, with the settings in the labels.
Bad options exit 2 with the reason.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from bearing_common.units import INCH_M


def build_parser() -> argparse.ArgumentParser:
    from bearing_common.catalog import CONDITIONS
    p = argparse.ArgumentParser(
        prog='simulate_record',
        description='Simulate a constant-speed record of a rig (a rig file: docs/rig_file.md) '
        'and write it as a bag folder in the layout bag_convert writes for a real one.')
    p.add_argument('--rig', default='seed_gearbox',
                   help='shipped rig name or path to a rig file (default '
                   'seed_gearbox; --list-rigs lists the shipped ones)')
    p.add_argument('--list-rigs', action='store_true', help='print the shipped rigs and exit')
    p.add_argument('-o', '--output', metavar='DIR',
                   help='bag folder to write (refused if it exists and is not empty, unless '
                   '--force)')
    p.add_argument('--force', action='store_true', help='replace an existing output folder')
    p.add_argument('--condition', default='healthy', choices=CONDITIONS,
                   help='bearing condition (default healthy)')
    p.add_argument('--bearing', default='', metavar='NAME',
                   help="the rig file's bearing the model simulates, with the defect (default "
                   "the monitored one; cwru_stand: drive_end, or fan_end for a fan-end record)")
    size = p.add_mutually_exclusive_group()
    size.add_argument('--defect-size-in', type=float, metavar='IN',
                      help='defect diameter [in] (CWRU: 0.007, '
                      '0.014, 0.021); default the rig file\'s')
    size.add_argument('--defect-diameter-m', type=float, metavar='M', help='defect diameter [m]')
    depth = p.add_mutually_exclusive_group()
    depth.add_argument('--defect-depth-in', type=float, metavar='IN',
                       help='defect depth [in] (CWRU: 0.011)')
    depth.add_argument('--defect-depth-m', type=float, metavar='M',
                       help='defect depth [m]; default the rig file\'s')
    p.add_argument('--defect-width-m', type=float, metavar='M',
                   help='defect width across the raceway [m]; '
                   '0 = the diameter (default the rig file\'s)')
    p.add_argument('--defect-clock', type=float, metavar='H',
                   help='outer race only: clock position of the '
                   'defect (12 = top; CWRU: 3, 6 = load zone centre, 12); default the load zone')
    p.add_argument('--defect-track-offset-m', type=float, metavar='M',
                   help='ball only: distance on the ball from its rolling track to the spall [m] '
                   '(0 = on it; a spall clear of the race contacts strikes nothing); default '
                   'the rig file\'s')
    load = p.add_mutually_exclusive_group()
    load.add_argument('--load', metavar='NAME',
                      help="load setting of the rig file (e.g. '2 hp'); default the rig's "
                      "default")
    load.add_argument('--load-hp', type=int, metavar='HP',
                      help="motor load in hp: the setting '<HP> hp' (CWRU: 0-3)")
    p.add_argument('--motor-rpm', type=float,
                   help='override the load setting\'s motor speed [rpm]')
    p.add_argument('--radial-load-n', type=float,
                   help='override the load setting\'s radial load [N]')
    p.add_argument('--duration', type=float, default=10.0, metavar='S',
                   help='recorded duration [s] (default 10; whole blocks)')
    p.add_argument('--settle', type=float, default=0.5, metavar='S',
                   help='simulated first and dropped [s]: the '
                   'model starting from rest (default 0.5)')
    p.add_argument('--rate-hz', type=float, metavar='HZ',
                   help='sample rate of every stream [Hz] (CWRU: 12000, '
                   'or 48000 for the drive-end option); default the rig file\'s')
    p.add_argument('--stream-rate', action='append', default=[], metavar='SENSOR_ID=HZ',
                   help='sample rate of one stream [Hz] (repeatable)')
    p.add_argument('--model-rate-hz', type=float, metavar='HZ',
                   help='internal rate of the model and chain [Hz]; '
                   'every stream rate must divide it (default the rig file\'s)')
    p.add_argument('--model-mode', default='multibody', choices=('multibody', 'reduced'),
                   help='bearing model (default multibody; docs/model.md)')
    p.add_argument('--integrator', default='fast', choices=('fast', 'reference'),
                   help='multibody integrator (default fast)')
    p.add_argument('--seed', type=int, default=0,
                   help='seed of every random generator (default 0)')
    p.add_argument('--no-sensor-noise', action='store_true',
                   help='leave out the accelerometers\' electrical noise')
    p.add_argument('--block-duration', type=float, default=0.1, metavar='S',
                   help='duration of one AccelerometerBlock message in the bag [s] (default 0.1)')
    p.add_argument('--catalog-file', default='',
                   help='user bearing catalog YAML (as the nodes\' catalog_file)')
    return p


def settings_from_args(p: argparse.ArgumentParser, a: argparse.Namespace):
    """RecordSettings of the parsed options (``p.error``, exit 2, on an invalid one)."""
    import math

    from .record import RecordSettings
    for name in ('defect_size_in', 'defect_diameter_m', 'defect_depth_in', 'defect_depth_m',
                 'motor_rpm', 'radial_load_n', 'rate_hz', 'model_rate_hz'):
        v = getattr(a, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            p.error(f'--{name.replace("_", "-")} {v:g}: must be a finite number > 0')
    if (a.defect_width_m is not None
            and not (math.isfinite(a.defect_width_m) and a.defect_width_m >= 0)):
        p.error(f'--defect-width-m {a.defect_width_m:g}: must be >= 0 (0 = the diameter)')
    if not (math.isfinite(a.duration) and a.duration > 0):
        p.error(f'--duration {a.duration:g}: must be > 0 s')
    if not (math.isfinite(a.settle) and a.settle >= 0):
        p.error(f'--settle {a.settle:g}: must be >= 0 s')
    if not (math.isfinite(a.block_duration) and 0 < a.block_duration <= 10):
        p.error(f'--block-duration {a.block_duration:g}: must be in (0, 10] s')
    if a.defect_clock is not None:
        if a.condition != 'outer_race':
            p.error('--defect-clock is for --condition outer_race only (the '
                    f'{a.condition.replace("_", " ")} '
                    'turns, so its defect has no fixed clock position)')
        if not (math.isfinite(a.defect_clock) and 0 <= a.defect_clock <= 12):
            p.error(f'--defect-clock {a.defect_clock:g}: give a clock position 0..12 (12 = top)')
    if a.defect_track_offset_m is not None:
        if a.condition != 'ball':
            p.error('--defect-track-offset-m is for --condition ball only (a race spall lies on '
                    'its raceway)')
        if not (math.isfinite(a.defect_track_offset_m) and a.defect_track_offset_m >= 0):
            p.error(f'--defect-track-offset-m {a.defect_track_offset_m:g}: must be >= 0 m')
    if a.condition == 'healthy' and any(
            v is not None
            for v in (a.defect_size_in, a.defect_diameter_m, a.defect_depth_in, a.defect_depth_m)):
        p.error('a defect size is given with --condition healthy; give --condition inner_race, '
                'outer_race or ball')
    rates = {}
    for item in a.stream_rate:
        sid, eq, hz = item.partition('=')
        try:
            rates[sid] = float(hz)
        except ValueError:
            eq = ''
        if not eq or not sid or not (math.isfinite(rates.get(sid, math.nan)) and rates[sid] > 0):
            p.error(f'--stream-rate {item!r}: give SENSOR_ID=HZ with a rate > 0, e.g. '
                    'uniaxial=48000')
    return RecordSettings(
        condition=a.condition, bearing=a.bearing,
        defect_diameter_m=(a.defect_size_in * INCH_M if a.defect_size_in is not None
                           else a.defect_diameter_m),
        defect_depth_m=(a.defect_depth_in * INCH_M if a.defect_depth_in is not None
                        else a.defect_depth_m),
        defect_width_m=a.defect_width_m, defect_clock=a.defect_clock,
        defect_track_offset_m=a.defect_track_offset_m,
        load=(f'{a.load_hp} hp' if a.load_hp is not None else (a.load or '')),
        duration_s=a.duration, settle_s=a.settle, seed=a.seed, model_mode=a.model_mode,
        integrator=a.integrator, model_rate_hz=a.model_rate_hz, rates_hz=rates,
        radial_load_n=a.radial_load_n, motor_speed_rpm=a.motor_rpm,
        sensor_noise=not a.no_sensor_noise, catalog_file=a.catalog_file)


def main(args=None) -> int:
    p = build_parser()
    a = p.parse_args(sys.argv[1:] if args is None else args)
    from .rig.errors import RigConfigError, RigFileError
    from .rig.rig_file import load_rig, shipped_listing
    if a.list_rigs:
        print(shipped_listing('rigs', load_rig))
        return 0
    if not a.output:
        p.error('give the output bag folder: -o DIR')
    out = Path(a.output)
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not a.force:
        p.error(f'{out} exists and is not empty; choose another -o DIR or add --force to '
                'replace it')
    s = settings_from_args(p, a)
    try:
        rig = load_rig(a.rig, extra_catalog=a.catalog_file or None)
    except RigFileError as exc:
        p.error(str(exc))
    if a.rate_hz is not None:
        s.rates_hz = {st.sensor_id: a.rate_hz for st in rig.config.streams} | s.rates_hz
    from .record import simulate_recording
    try:
        rec = simulate_recording(rig, s, rig_name=a.rig)
    except RigConfigError as exc:
        p.error(f'the options do not fit rig {rig.name}: {exc}')
    except ValueError as exc:
        p.error(str(exc))
    from bearing_bag.convert import recording_to_bag
    if out.exists():
        shutil.rmtree(out) if out.is_dir() else out.unlink()
    recording_to_bag(rec, out, block_duration_s=a.block_duration)
    st = rec.streams
    print(f'wrote {out}: rig {rig.name}, {rec.provenance["fault_label"]} ({rec.condition}), load '
          f'{rec.load}, shaft {rec.shaft_hz * 60:.1f} rpm; ' + '; '.join(
              f'accel/{x.sensor_id} {", ".join(x.channel_names)} at {x.sample_rate_hz:g} Hz, '
              f'{x.duration_s:g} s'
              for x in st))
    return 0


if __name__ == '__main__':
    sys.exit(main())
