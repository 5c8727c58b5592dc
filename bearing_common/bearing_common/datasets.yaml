# User catalog: bearings of public data sets that the packaged catalog (bearings.yaml) does
# not hold. It is also the example of a user catalog file: give such a file to the
# diagnostic node, the simulation and the converters as `catalog_file` (or list it in the
# environment variable BEARING_CATALOG, several files separated by ':'). An entry adds to
# or replaces the packaged entry of the same name.
#
# A diagnostics-only entry needs only the kinematic fields below (element_type,
# num_elements, element_diameter_m, pitch_diameter_m, contact_angle_rad); `source` and
# `notes` are optional text. The physics model also needs the model fields of a full
# entry (groove radii, clearance, ring sizes and masses, cage, material, lubricant) and
# refuses an entry without them, naming the missing fields. SI units (m, rad).
#
# The bag converters label CWRU fan-end records with SKF_6203_2RS from this file.

bearings:
  SKF_6203_2RS:
    source: "CWRU Bearing Data Center, fan-end bearing 6203-2RS JEM SKF (bearing specifications page): ball diameter 0.2656 in, pitch diameter 1.122 in, 8 balls; published defect frequencies x running speed: BPFI 4.9469, BPFO 3.0530, FTF 0.3817, BSF 1.9875"
    element_type: ball
    num_elements: 8
    element_diameter_m: 6.74624e-3   # 0.2656 in
    pitch_diameter_m: 28.4988e-3     # 1.122 in
    contact_angle_rad: 0.0
    notes: "Diagnostics-only entry. Bore 0.6693 in (17 mm), outside diameter 1.5748 in (40 mm), width 0.4724 in (12 mm)."

  Rexnord_ZA_2115:
    source: "NASA IMS bearing data set (Qiu, Lee, Lin, Yu, University of Cincinnati; NASA Prognostics Data Repository), readme: Rexnord ZA-2115 double-row bearing, 16 rollers in each row, pitch diameter 2.815 in, roller diameter 0.331 in, tapered contact angle 15.17 deg; shaft at 2000 rpm"
    element_type: roller
    num_elements: 16                 # per row; both rows have the same fault frequencies
    element_diameter_m: 8.4074e-3    # 0.331 in
    pitch_diameter_m: 71.501e-3      # 2.815 in
    contact_angle_rad: 0.264766      # 15.17 deg
    notes: "Diagnostics-only entry. At 2000 rpm: BPFO 236.4 Hz, BPFI 296.9 Hz, BSF 139.9 Hz, FTF 14.8 Hz (Qiu et al., J. Sound Vib. 289 (2006) 1066-1090)."
