# The FELDs experiment, ZARM drop tower, Bremen, November 2014 (felds' built-in default).
# Sources: thesis Table 2.1 (magnet, "hypothesized" by its author), §1.3 (probe, tether),
# §3.1 and §3.4 (SEC masses, springs), §4.2 (load cells, cameras), Table 4.1 (drops), ch. 5
# (what the drops' recordings showed). A value the thesis does not give is marked "assumed",
# with the figure it was chosen to match (docs/campaign.md).
felds: 1

environment:
  gravity: 0                   # microgravity (10^-6 g is below anything felds resolves)
  duration: 4.74 s             # drop mode; 9.3 s in catapult mode
  air_density: 1.225 kg/m^3    # the capsule holds air (thesis eq. 5.1)

magnet:
  model: pot-core              # the coil in its grey-iron pot core, as flown (§6.1), by the FEM;
                               # magnet.model=coil for the bare coil
  coil:
    r_inner: 20 mm
    r_outer: 35 mm
    turns: 1100
    wire_diameter: 0.6 mm
    # fill: absent = pi/4, layer-wound round wire in square packing
    resistivity: 1.68e-8 Ohm m # copper at 20 degC
    # length: absent, so it follows from turns, wire and fill (26.4 mm)
  supply:
    voltage: 12 V              # the 24 V magnet run at 12 V, 13 W (thesis §2.1)
  core:                        # for magnet.model: pot-core
    radius: 50 mm              # Table 2.1
    height: 40 mm              # assumed, not in the thesis: with it iron and copper weigh 2.25 kg,
                               # the 2.2 kg of §6.1.1
    material: grey-cast-iron   # §6.1

probe:
  model: sphere
  radius: 25 mm                # 5 cm hollow iron sphere
  shell: 3 mm
  mass: 218 g                  # weighed (§5.3.1); the design's 150 g (§1.3) before the shell
  mu_r: 1000

gun:
  distance: 34 cm              # magnet face to probe surface (Table 4.1, D)
  compression: 21 mm           # drop 1 (Table 4.1, S)
  misalignment: 0 deg
  friction: 0.1 N              # guide friction, the largest of the pulley tests (§3.4.3)
  ring_mass: 0 g               # assumed: not in the thesis; with 0 g drop 4 leaves at 0.1094 m/s
                               # against the 0.1096 m/s measured on video (§5.2.1)
  release: spring              # Table 4.1, R = 1: a torsion spring opens the restraint
  spring:
    stiffness: 35 N/m          # §3.4: the microgravity springs were 17 and 35 N/m
    mass: 8.185 g

tether:                        # as for drop 1; each drop below sets its own (thesis §5.1.2-5.1.6)
  length: 55 cm
  friction: 10 mN              # drop 1's axial friction (§5.1.2, +-2 mN) ...
  friction_time: 0.4 s         # ... over the 0.4 s it was measured; none after (assumed: it "acts
                               # for a limited period of time", §5.1.3)
  lateral_friction: 0.5 mN     # drop 1's (§5.1.6)
  viscous_friction: 0 N s/m
  jam:                         # the tether bunched at the GUN's central screw (§4.1, §5.2)
    mu: 0.2                    # assumed: a textile line on steel
    wrap: 180 deg              # assumed: with mu, 6 mN becomes the ~11 mN of drop 4 (§5.2.1)
    spring: {time: 1.5 s, form_time: 0.2 s} # drop 4 (§5.2.1); form time assumed
    thread: {time: 1.0 s, form_time: 0.2 s} # drop 5 (§5.2.2); form time assumed

sec:
  structure_mass: 410 g        # m1 of Fig. 3.1
  magnet_mass: 2280 g          # m2: electromagnet and support
  magnet_offset: {x: 3 mm, y: 0 mm} # assumed: the "imperfection in the assembly" that §5.3
                               # blames for the rocking after release; 3 mm show it at 30 Hz
                               # in cells 2 and 3 from the release to the impact (Fig. 4.5)
  load_cells:
    count: 3
    capacity: 3 kg
    deflection: 0.4 mm         # full scale (§3.2): about 73.6 kN/m each (§5.3: ~75000 N/m)
    radius: 60 mm              # assumed, not in the thesis: where the cells stand
  dampers:
    count: 3
    stiffness: 25 kN/m         # assumed, not in the thesis: puts the first mode at its ~25 Hz (Fig. 3.6)
    damping_ratio: 0.011       # fitted: the release oscillation dies within the ~1.6 s that
                               # every drop shows (§5.3); natural rubber's 0.05 (§3.1) gave 0.35 s
    radius: 44 mm              # assumed, not in the thesis: puts the magnet's rocking at the
                               # 30 Hz of Fig. 4.5 (§5.3 attributes it to rocking)
  contact:                     # probe on magnet (eq. 3.5); §3.3 measured it but gives no values:
    stiffness: 5.6e7 N/m       # assumed: a 0.2 ms contact, as the Brinell estimates of Table 2.3
    damping: 1500 N s/m        # assumed: restitution 0.5 on a fixed face (linear contact law)

load_cells:                    # the measurement chain (§4.2.1)
  excitation: 10 V
  sensitivity: 2 mV/V
  amplifier_range: 10 V
  adc_bits: 16
  sample_rate: 1000 Hz         # 4950 Hz in drop 1
  noise: 1 mV                  # assumed: rms at the ADC, about three of its steps

# §4.2.2: the upper pair, Photron Fastcams triggered by the capsule at the release, looks at
# the docking at 90 degrees to each other; the lower pair, GoPros started by hand before the
# drop, sees the whole flight through wide-angle lenses, rotated about 20 degrees from the
# first. Where they stood, their lenses and noise are assumed (the thesis gives none): chosen
# so that each pair sees what §5.1.1 says it saw. The GoPros' start times are what the LED
# flash lets the analysis find.
cameras:
  photron_1: {fps: 1000, width: 512, height: 512, x: 40 cm, y: 0 cm, z: 6 cm,
              look_x: 0 cm, look_y: 0 cm, look_z: 6 cm, focal_length: 1000, cx: 258.3,
              cy: 252.9, k1: -0.02, exposure: 0.5 ms, start: 2 s, read_noise: 1.2, gain: 30}
  photron_2: {fps: 1000, width: 512, height: 512, x: 0 cm, y: 40 cm, z: 6 cm,
              look_x: 0 cm, look_y: 0 cm, look_z: 6 cm, focal_length: 1004, cx: 253.6,
              cy: 257.2, k1: -0.03, exposure: 0.5 ms, start: 2 s, read_noise: 1.2, gain: 30}
  gopro_1: {fps: 100, width: 1280, height: 960, x: 42.29 cm, y: 15.39 cm, z: 20 cm,
            look_x: 0 cm, look_y: 0 cm, look_z: 20 cm, focal_length: 560, cx: 646.1, cy: 483.7,
            k1: -0.18, k2: 0.03, p1: 0.0004, p2: -0.0003, exposure: 4 ms,
            start: 1.6237 s, read_noise: 2, gain: 10}
  gopro_2: {fps: 100, width: 1280, height: 960, x: -15.39 cm, y: 42.29 cm, z: 20 cm,
            look_x: 0 cm, look_y: 0 cm, look_z: 20 cm, focal_length: 563, cx: 637.4, cy: 478.2,
            k1: -0.17, k2: 0.028, p1: -0.0002, p2: 0.0005, exposure: 4 ms,
            start: 1.3871 s, read_noise: 2, gain: 10}

# The LED that synchronises the GoPros with the Photrons (§4.2.2); assumed: where all four
# cameras see it, 50 ms after the release.
flash:
  time: 2.05 s
  duration: 15 ms
  x: 6 cm
  y: 6 cm
  z: 12 cm

# Table 4.1 (compression, distance, misalignment, release, docked), with what the analysis of
# each drop's video found: the tether's axial friction and the time it was measured over
# (§5.1.2-5.1.3, §5.2), its lateral friction (§5.1.6), whether the tether jammed (§4.1);
# and what was recorded: the launch speed (§5.2.1), the gap where the path bent towards the
# axis (§5.1.6). Drops 4 and 5: the friction before the jam is drop 4's (§5.2.1), and its
# lateral friction is not known (0).
drops:
  drop1: {compression: 21 mm, distance: 34 cm, misalignment: 0 deg, release: 1, jammed: false,
          tether_friction: 10 mN, friction_time: 0.4 s, lateral_friction: 0.5 mN,
          load_cell_rate: 4950 Hz, docked: true, recorded_bend: 3.2 cm}
  drop2: {compression: 12 mm, distance: 34 cm, misalignment: 0 deg, release: 1, jammed: false,
          tether_friction: 6 mN, friction_time: 1.0 s, lateral_friction: 0.8 mN,
          load_cell_rate: 1000 Hz, docked: true, recorded_bend: 5.5 cm}
  drop3: {compression: 12 mm, distance: 34 cm, misalignment: 0 deg, release: 1, jammed: false,
          tether_friction: 3 mN, friction_time: 0.45 s, lateral_friction: 0.1 mN,
          load_cell_rate: 1000 Hz, docked: true, recorded_bend: 5 cm}
  drop4: {compression: 12 mm, distance: 34 cm, misalignment: 2.5 deg, release: 1, jammed: true,
          tether_friction: 6 mN, friction_time: 1.5 s, lateral_friction: 0 mN,
          load_cell_rate: 1000 Hz, docked: false, recorded_launch_speed: 0.1096 m/s}
  drop5: {compression: 12 mm, distance: 41 cm, misalignment: 2.5 deg, release: 2, jammed: true,
          tether_friction: 6 mN, friction_time: 1.0 s, lateral_friction: 0 mN,
          load_cell_rate: 1000 Hz, docked: false}
