# Bearing catalog: the one source of truth for bearing geometry, material,
# lubricant and masses, read by the physics model (bearing_sim) and by the
# diagnostic node (bearing_diag). SI units throughout (m, kg, Pa, Pa*s, N/m).
#
# Provenance of each entry is given in `source`. Values marked "estimate" in
# `notes` are not published by the maker and were derived from the geometry
# (steel density, ring cross-sections); they only affect the dynamics, not the
# kinematic fault frequencies.

materials:
  bearing_steel:          # AISI 52100, through-hardened
    youngs_modulus_pa: 2.08e11
    poisson_ratio: 0.3
    density_kg_m3: 7850.0

lubricants:
  iso_vg68_mineral:       # typical gearbox oil at ~40 degC
    dynamic_viscosity_pa_s: 0.060
    pressure_viscosity_pa_inv: 2.0e-8   # Barus alpha
    # Traction curve parameters (mu = mu_max * tanh(slide_to_roll / sr_knee)),
    # a common regularised EHL traction law (see Spikes 2015; Gupta 1984).
    traction_mu_max: 0.06
    traction_sr_knee: 0.02

bearings:
  ER16K:
    source: "Rexnord/Link-Belt ER16K insert bearing; seed Table 1 and shared/docs/domain.md"
    element_type: ball
    num_elements: 9
    element_diameter_m: 7.9375e-3
    pitch_diameter_m: 38.51e-3
    contact_angle_rad: 0.0
    inner_groove_radius_m: 4.1e-3
    outer_groove_radius_m: 4.1e-3
    radial_clearance_m: 0.0        # diametral clearance / 2; estimate (C0 insert bearings are near zero)
    bore_m: 25.4e-3
    outer_diameter_m: 52.0e-3
    width_m: 21.4e-3               # outer ring width; estimate
    inner_ring_mass_kg: 0.090      # estimate (extended inner ring with set screws)
    outer_ring_mass_kg: 0.075      # estimate
    cage_mass_kg: 0.006            # estimate (pressed steel)
    cage_sheet_thickness_m: 0.6e-3 # estimate (pressed-steel ribbon cage of this size)
    cage_bar_width_m: 3.0e-3       # estimate
    material: bearing_steel
    lubricant: iso_vg68_mineral
    notes: "Kinematic multiples: BPFO 3.572, BPFI 5.428, FTF 0.3969, BSF 2.32 x shaft frequency. Masses are estimates."

  SKF_6205_2RS:
    source: "CWRU Bearing Data Center, drive-end bearing SKF 6205-2RS JEM; SKF catalogue"
    element_type: ball
    num_elements: 9
    element_diameter_m: 7.94004e-3   # 0.3126 in
    pitch_diameter_m: 39.0398e-3     # 1.537 in
    contact_angle_rad: 0.0
    inner_groove_radius_m: 4.13e-3   # f = 0.52; estimate
    outer_groove_radius_m: 4.13e-3
    radial_clearance_m: 0.0
    bore_m: 25.0e-3
    outer_diameter_m: 52.0e-3
    width_m: 15.0e-3
    inner_ring_mass_kg: 0.045        # estimate (total bearing mass 0.128 kg per SKF)
    outer_ring_mass_kg: 0.055        # estimate
    cage_mass_kg: 0.004              # estimate
    cage_sheet_thickness_m: 0.6e-3   # estimate (pressed-steel ribbon cage, as fitted to the 6205-2RS)
    cage_bar_width_m: 3.0e-3         # estimate
    material: bearing_steel
    lubricant: iso_vg68_mineral
    notes: "Kinematic multiples: BPFO 3.5848, BPFI 5.4152, FTF 0.39828, BSF 2.357 x shaft frequency."

  SKF_6203_2RS:
    source: "CWRU Bearing Data Center, fan-end bearing 6203-2RS JEM SKF (bearing specifications page): ball diameter 0.2656 in, pitch diameter 1.122 in, 8 balls; SKF catalogue 6203-2RSH: 17 x 40 x 12 mm"
    element_type: ball
    num_elements: 8
    element_diameter_m: 6.74624e-3   # 0.2656 in
    pitch_diameter_m: 28.4988e-3     # 1.122 in
    contact_angle_rad: 0.0
    inner_groove_radius_m: 3.51e-3   # f = 0.52; estimate
    outer_groove_radius_m: 3.51e-3
    radial_clearance_m: 0.0
    bore_m: 17.0e-3
    outer_diameter_m: 40.0e-3
    width_m: 12.0e-3
    inner_ring_mass_kg: 0.022        # estimate (about 0.065 kg in all, 8 balls 0.010 kg)
    outer_ring_mass_kg: 0.027        # estimate
    cage_mass_kg: 0.003              # estimate
    cage_sheet_thickness_m: 0.5e-3   # estimate (pressed-steel ribbon cage)
    cage_bar_width_m: 2.5e-3         # estimate
    material: bearing_steel
    lubricant: iso_vg68_mineral
    notes: "The model's entry of the CWRU fan-end bearing (bearing_common/datasets.yaml holds the same kinematic fields, diagnostics-only, for the converters). Groove radii, masses and cage are estimates scaled from the SKF_6205_2RS entry by the ring cross-sections. Kinematic multiples: BPFO 3.0530, BPFI 4.9469, FTF 0.3817, BSF 1.9939 x shaft frequency."

  MFPT_NICE:
    source: "MFPT Condition Based Maintenance Fault Database (NICE bearing); shared/data/real/README.md"
    element_type: ball
    num_elements: 8
    element_diameter_m: 5.969e-3     # 0.235 in
    pitch_diameter_m: 31.623e-3      # 1.245 in
    contact_angle_rad: 0.0
    inner_groove_radius_m: 3.10e-3   # f = 0.52; estimate
    outer_groove_radius_m: 3.10e-3
    radial_clearance_m: 0.0
    bore_m: 20.0e-3                  # estimate
    outer_diameter_m: 42.0e-3        # estimate
    width_m: 12.0e-3                 # estimate
    inner_ring_mass_kg: 0.030        # estimate
    outer_ring_mass_kg: 0.035        # estimate
    cage_mass_kg: 0.003              # estimate
    cage_sheet_thickness_m: 0.5e-3   # estimate
    cage_bar_width_m: 2.5e-3         # estimate
    material: bearing_steel
    lubricant: iso_vg68_mineral
    notes: "At 25 Hz shaft: BPFO 81.125 Hz, BPFI 118.875 Hz, FTF 14.8375 Hz, BSF 63.91 Hz."
