"""Signal processing for bearing diagnostics: pure numpy/scipy functions, no ROS imports.

Modules
-------
spectrum      amplitude spectrum, sub-bin peak estimation
envelope      band-pass + squared envelope spectrum (SES)
kurtogram     spectral kurtosis / fast kurtogram band selection
order         computed order tracking (angular resampling), order spectrum
detection     fault-line search with slip tolerance, harmonics, noise floor, persistence
speed         tacho-less shaft speed estimation from the vibration
plan          analysis configuration, automatic overlap, window planning
window        one analysis window of a multi-channel stream (analyze_window)
stream        the per-sensor pipeline: buffering, persistence, StreamDiagnoser
analysis      the pipeline over a whole recording, speed callbacks; re-exports the pipeline's API
record_stats  statistics of a whole record (RMS, kurtosis, crest factor, SES lines, band powers)
"""
