# A 1 g laboratory test of the FELDs set-up (thesis §3.4.2): the SEC above the GUN, gravity
# along +z (towards the GUN), the probe launched upwards against it.
felds: 1

environment:
  gravity: 9.80665 m/s^2
  duration: 2 s
  air_density: 1.204 kg/m^3     # 20 degC, sea level

magnet:
  model: coil
  coil: {r_inner: 20 mm, r_outer: 35 mm, turns: 1100, wire_diameter: 0.6 mm}
  supply: {voltage: 12 V}

probe:
  model: sphere
  radius: 25 mm
  shell: 3 mm
  mass: 150 g

gun:
  distance: 34 cm
  compression: 45 mm            # a stiffer gravity spring is needed on the ground
  spring: {stiffness: 80 N/m, mass: 21 g}   # §3.4.4, eq. 3.27

tether:
  length: 55 cm
  friction: 100 mN              # §3.4.3, pulley tests: 0.02-0.1 N
