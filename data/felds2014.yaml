# The FELDs experiment, ZARM drop tower, Bremen, November 2014 (felds' built-in default).
# Sources: thesis Table 2.1 (magnet, "hypothesized" by its author), §1.3 (probe, tether),
# §3.1 and §3.4 (SEC masses, springs), §4.2 (load cells, cameras), Table 4.1 (drops).
felds: 1

environment:
  gravity: 0                   # microgravity (10^-6 g is below anything felds resolves)
  duration: 4.74 s             # drop mode; 9.3 s in catapult mode
  air_density: 1.225 kg/m^3    # the capsule holds air (thesis eq. 5.1)

magnet:
  model: coil                  # the bare coil; pot-core adds the iron (felds fem)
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
    height: 40 mm              # not in the thesis: 2.2 kg with the copper (§6.1.1)
    material: grey-cast-iron   # §6.1

probe:
  model: sphere
  radius: 25 mm                # 5 cm hollow iron sphere
  shell: 3 mm
  mass: 150 g
  mu_r: 1000

gun:
  distance: 34 cm              # magnet face to probe surface (Table 4.1, D)
  compression: 21 mm           # drop 1 (Table 4.1, S)
  misalignment: 0 deg
  spring:
    stiffness: 35 N/m          # §3.4: the microgravity springs were 17 and 35 N/m
    mass: 8.185 g

tether:
  length: 55 cm
  friction: 0 N                # fitted per drop in the analysis (thesis §5.2)
  lateral_friction: 0 N
  viscous_friction: 0 N s/m

sec:
  structure_mass: 410 g        # m1 of Fig. 3.1
  magnet_mass: 2280 g          # m2: electromagnet and support
  load_cells:
    count: 3
    capacity: 3 kg
    deflection: 0.4 mm         # full scale (§3.2): about 73.6 kN/m each (§5.3: ~75000 N/m)
  dampers:
    count: 3
    stiffness: 25 kN/m         # not in the thesis: puts the first mode at its ~25 Hz (Fig. 3.6)
    damping_ratio: 0.05        # natural rubber (§3.1)

load_cells:                    # the measurement chain (§4.2.1)
  excitation: 10 V
  sensitivity: 2 mV/V
  amplifier_range: 10 V
  adc_bits: 16
  sample_rate: 1000 Hz         # 4950 Hz in drop 1

cameras:
  photron_1: {fps: 1000, width: 512, height: 512}
  photron_2: {fps: 1000, width: 512, height: 512}
  gopro_1: {fps: 100, width: 1280, height: 960}
  gopro_2: {fps: 100, width: 1280, height: 960}

drops:                         # Table 4.1
  drop1: {compression: 21 mm, distance: 34 cm, misalignment: 0 deg, release: 1, docked: true, load_cell_rate: 4950 Hz}
  drop2: {compression: 12 mm, distance: 34 cm, misalignment: 0 deg, release: 1, docked: true, load_cell_rate: 1000 Hz}
  drop3: {compression: 12 mm, distance: 34 cm, misalignment: 0 deg, release: 1, docked: true, load_cell_rate: 1000 Hz}
  drop4: {compression: 12 mm, distance: 34 cm, misalignment: 2.5 deg, release: 1, docked: false, load_cell_rate: 1000 Hz}
  drop5: {compression: 12 mm, distance: 41 cm, misalignment: 2.5 deg, release: 2, docked: false, load_cell_rate: 1000 Hz}
