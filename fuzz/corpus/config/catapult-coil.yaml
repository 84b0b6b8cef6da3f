# The FELDs probe against an air-core coil of the same electrical specification in the
# ZARM catapult mode (9.3 s of microgravity): the §6.1.2 study with an iron-free target.
felds: 1

environment:
  duration: 9.3 s

magnet:
  model: coil
  coil:
    r_inner: 35 mm              # a large, flat coil reaches farther (Fig. 6.5)
    r_outer: 50 mm
    turns: 712                  # same wire and resistance as 1100 turns at 20-35 mm
    wire_diameter: 0.6 mm
  supply:
    voltage: 12 V

probe:
  model: sphere
  radius: 25 mm
  shell: 3 mm
  mass: 150 g

gun:
  distance: 20 cm
  misalignment: 1 deg

tether:
  length: 35 cm
