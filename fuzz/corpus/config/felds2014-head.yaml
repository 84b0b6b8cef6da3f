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
