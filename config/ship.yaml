# shroudfan_sim default ship, seaway, wind and air-wake (world/ship.py, world/wind.py).
#
# Every leaf is {value, unit, source}, as in config/vehicle.yaml; ship.load_config()
# validates it (missing key, wrong unit, wrong shape or non-physical value -> ParameterError
# naming the dotted key).  Axes: ship body x forward, y starboard, z down (FRD), origin at
# the ship's centre of gravity; inertial frame NED with d = 0 at the mean sea surface.
#
# The reference ship is a ~125 m (waterline) frigate of the FFG-7 (Oliver Hazard Perry)
# class, the ship whose simplified geometry (the TTCP Simple Frigate Shape, SFS/SFS2) is the
# standard air-wake test case.  Values marked "assumed" are engineering choices with the
# reason given; a user with the RAOs of a real ship should replace the motion section.

sea_states:
  # index = sea state code 0..9
  significant_height: {value: [0.0, 0.05, 0.3, 0.88, 1.88, 3.25, 5.0, 7.5, 11.5, 14.0], unit: m, source: "WMO sea state code 3700 height bands (0 / 0-0.1 / 0.1-0.5 / 0.5-1.25 / 1.25-2.5 / 2.5-4 / 4-6 / 6-9 / 9-14 / >14 m); the value is the band mean of the NATO open-ocean North Atlantic table (Bales, Lee & Voelker, Standardized wave and wind environments for NATO operational areas, DTNSRDC/SPD-0919-01, 1981; NATO STANAG 4194); 14 m for code 9 is the band's lower limit"}
  modal_period: {value: [1.0, 1.0, 7.5, 7.5, 8.8, 9.7, 12.4, 15.0, 16.4, 20.0], unit: s, source: "most probable modal (peak) period T_p per sea state, NATO open-ocean North Atlantic table (Bales et al. 1981, as tabulated in Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2011, ch. 8); codes 0-1 have no period in the table (1 s placeholder, negligible energy)"}

spectrum:
  jonswap_gamma: {value: 3.3, unit: "1", source: "JONSWAP mean peak enhancement factor (Hasselmann et al. 1973, Dtsch. Hydrogr. Z. A8(12)); used only with spectrum='jonswap'"}
  jonswap_sigma: {value: [0.07, 0.09], unit: "1", source: "JONSWAP spectral width below / above the peak (Hasselmann et al. 1973)"}
  frequency_range: {value: [0.6, 5.0], unit: "1", source: "discretised band in multiples of the peak frequency: the Bretschneider spectrum has 6e-5 of its variance below 0.6 w_p and 0.2 % above 5 w_p (its cumulative distribution exp(-1.25 (w_p/w)^4))"}
  components: {value: 512, unit: "1", source: "assumed: number of wave components (one random direction each, single-summation method, jittered frequencies: no periodicity); 512 keeps the seed-to-seed scatter of the narrow-band roll RMS near 15 % (23 % with 256) at ~60 us per step"}
  spreading_exponent: {value: 2.0, unit: "1", source: "directional spreading D(mu) ~ cos^n(mu), |mu| < pi/2; n = 2 is the ITTC cos^2 spreading for short-crested wind seas (ITTC Recommended Procedure 7.5-02-07-02.1; Lewis, Principles of Naval Architecture vol. III, 1989, ch. 8); 0 gives long-crested waves"}

hull:
  length: {value: 124.4, unit: m, source: "FFG-7 class waterline length (408 ft; Jane's Fighting Ships)"}
  beam: {value: 13.7, unit: m, source: "FFG-7 class beam (45 ft; Jane's Fighting Ships)"}
  draft: {value: 4.5, unit: m, source: "FFG-7 class hull draught (sonar dome excluded; Jane's Fighting Ships)"}
  cg_height: {value: 1.5, unit: m, source: "assumed: centre of gravity 1.5 m above the waterline (KG about 6 m for a 4.5 m draught, typical of frigates, Lewis PNA vol. I)"}
  metacentric_height: {value: 1.1, unit: m, source: "assumed: GM of a frigate in the full-load condition (1.0-1.3 m); enters the roll period below"}

motion:
  # Linear RAOs (ship.py): Froude-Krylov excitation of a box-shaped waterplane L x B
  # (length/beam averaging, depth attenuation exp(-k T)) times a second-order response
  # at the encounter frequency for heave, roll and pitch (Lewis PNA vol. III ch. 8;
  # Jensen, Mansour & Olsen, Estimation of ship motions using closed-form expressions,
  # Ocean Eng. 31, 2004); surge, sway and yaw follow the averaged water-particle motion.
  heave_period: {value: 5.2, unit: s, source: "derived: 2 pi sqrt((m + A33) / (rho g A_wp)) with A33 = m (added mass of the order of the displaced mass for slender ships, Lewis PNA vol. III), m = 4.1e6 kg, A_wp = 0.78 L B = 1330 m^2 -> 4.9 s, rounded up for the flare of a frigate hull; frigates of this size have heave periods of 5-6 s"}
  heave_damping: {value: 0.25, unit: "1", source: "assumed: heave and pitch are strongly damped by wave radiation, equivalent damping ratio 0.2-0.3 near resonance (Lewis PNA vol. III ch. 8; Faltinsen, Sea Loads on Ships and Offshore Structures, 1990)"}
  pitch_period: {value: 5.0, unit: s, source: "derived: 2 pi sqrt((I55 + A55) / (rho g I_L)), radius of gyration 0.25 L, A55 = I55, I_L = 0.7 B L^3 / 12 -> 4.5 s, rounded up; close to the heave period as for most ships (Lewis PNA vol. III)"}
  pitch_damping: {value: 0.25, unit: "1", source: "assumed: as heave_damping"}
  roll_period: {value: 10.2, unit: s, source: "IMO 2008 Intact Stability Code, Part A 2.3 (weather criterion): T = 2 C B / sqrt(GM), C = 0.373 + 0.023 B/d - 0.043 L/100 = 0.39, with B = 13.7 m, d = 4.5 m, L = 124.4 m, GM = 1.1 m"}
  roll_damping: {value: 0.08, unit: "1", source: "assumed: equivalent linear roll damping ratio of a frigate with bilge keels, 0.05-0.10 (Himeno, Prediction of ship roll damping, Univ. Michigan NAME 239, 1981; ITTC Recommended Procedure 7.5-02-07-04.5); no active fins"}
  roll_wave_slope_factor: {value: 0.75, unit: "1", source: "effective wave slope coefficient of roll excitation, 0.6-0.8 for ship sections (Lewis PNA vol. III ch. 8)"}
  surge_gain: {value: 1.0, unit: "1", source: "long-wave limit: a free-floating body follows the horizontal water-particle displacement (linear wave theory); the averaging over L x B removes short waves"}
  sway_gain: {value: 1.0, unit: "1", source: "as surge_gain"}
  yaw_gain: {value: 1.0, unit: "1", source: "as surge_gain: yaw follows the along-ship gradient of the sway displacement; set to 0 for a ship with a tight heading autopilot"}

deck:
  spot: {value: [-45.0, 0.0, -4.5], unit: m, source: "assumed: landing spot on the centreline at the middle of a 24 m flight deck whose aft edge is 57 m aft of the c.g., 4.5 m above the c.g. (flight deck about 6 m above the waterline, as on FFG-7-class ships)"}
  hangar_face: {value: -33.0, unit: m, source: "assumed: hangar aft face 12 m forward of the spot (half the flight deck length)"}
  aft_edge: {value: -57.0, unit: m, source: "assumed: the flight deck's stern edge 57 m aft of the c.g. (a 24 m flight deck from the hangar face, FFG-7-like; see spot)"}
  width: {value: 13.7, unit: m, source: "assumed: the flight deck spans the full beam (hull.beam)"}
  hangar_height: {value: 6.0, unit: m, source: "assumed: hangar roof 6 m above the flight deck (SFS2-like superstructure step; the length scale of the air-wake model)"}
  hangar_width: {value: 13.7, unit: m, source: "assumed: full-beam hangar as on the SFS2 (the worst case for the wake over the deck)"}

wind:
  reference_height: {value: 10.0, unit: m, source: "WMO standard height of surface wind observations (WMO-No. 8, Guide to Meteorological Instruments)"}
  charnock: {value: 0.0144, unit: "1", source: "Charnock constant of the sea-surface roughness z0 = alpha u*^2 / g (Charnock 1955; alpha = 0.0144 from Garratt, Review of drag coefficients over oceans and continents, Mon. Wea. Rev. 105, 1977)"}
  von_karman_constant: {value: 0.41, unit: "1", source: "von Karman constant of the logarithmic profile (Garratt 1977: 0.41 +- 0.025)"}
  power_law_exponent: {value: 0.12, unit: "1", source: "power-law exponent of the mean profile over open sea with waves (DNV-RP-C205, Environmental conditions and environmental loads, sec. 2.3)"}
  turbulence_intensity_factor: {value: 1.0, unit: "1", source: "multiplies the MIL-F-8785C low-altitude intensities (1 = as specified: sigma_w = 0.1 W20); lower it for the smoother marine boundary layer if desired"}
  min_airspeed: {value: 1.0, unit: m/s, source: "assumed: lower bound of the speed at which the frozen turbulence is traversed (hover in calm air); MIL-F-8785C gives no model for V -> 0"}
  min_height: {value: 3.048, unit: m, source: "MIL-F-8785C low-altitude model valid from 10 ft; lower heights are clamped to 10 ft"}

airwake:
  # Built-in engineering model of the wake behind the hangar (wind.py): a 3-D backward-facing
  # step.  Lengths in hangar heights H, velocities in the wind-over-deck speed U.
  recirculation_length: {value: 1.5, unit: "1", source: "assumed: reattachment of the hangar shear layer 1-2 H behind the hangar face in head winds (CFD/wind tunnel of the SFS2, Forrest & Owen, Comput. Fluids 39, 2010; at-sea measurements behind a hangar-like step, Luznik et al., J. Atmos. Oceanic Technol. 30, 2013: the recirculation covers most of the flight deck); shorter than the 6-8 H of a 2-D step (Eaton & Johnston, AIAA J. 19, 1981) because the flow closes in from the sides"}
  velocity_deficit: {value: 0.8, unit: "1", source: "assumed: mean streamwise velocity in the recirculation zone about 0.2 U (0 to 0.3 U in the SFS2 data, Forrest & Owen 2010)"}
  recovery_length: {value: 3.0, unit: "1", source: "assumed: e-folding length (in H) of the deficit downstream of reattachment (backward-facing-step recovery, Eaton & Johnston 1981)"}
  downwash: {value: 0.15, unit: "1", source: "assumed: peak mean downwash 0.1-0.2 U over the deck behind the hangar (SFS2 headwind, Forrest & Owen 2010)"}
  turbulence_intensity: {value: 0.15, unit: "1", source: "assumed: added turbulence intensity sigma/U in the hangar shear layer, 0.1-0.2 (SFS2 wind tunnel data of NRC Canada as compared by Forrest & Owen 2010)"}
  shear_layer_spreading: {value: 0.17, unit: "1", source: "vorticity-thickness growth rate of a single-stream plane mixing layer, d delta / dx = 0.16-0.18 (Brown & Roshko, J. Fluid Mech. 64, 1974; Pope, Turbulent Flows, 2000, sec. 5.4)"}
  initial_thickness: {value: 0.1, unit: "1", source: "assumed: shear-layer thickness at the hangar edge, 0.1 H (roof boundary layer)"}
  edge_width: {value: 0.15, unit: "1", source: "assumed: width (in H) of the lateral edges of the wake (side shear layers)"}
  scale_length: {value: 1.0, unit: "1", source: "assumed: integral scale of the wake turbulence equal to the hangar height (the separation height sets the energetic eddies of a step flow)"}
  max_relative_angle: {value: 1.5707963, unit: rad, source: "the built-in wake fades as cos^2 of the wind-over-deck angle and vanishes beyond 90 deg (winds from abaft the beam carry the hangar wake away from the flight deck)"}
