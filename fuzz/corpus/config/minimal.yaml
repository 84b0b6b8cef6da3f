felds: 1
environment: {duration: 4.74 s}
magnet:
  model: coil
  coil: {r_inner: 20 mm, r_outer: 35 mm, turns: 1100, wire_diameter: 0.6 mm}
  supply: {voltage: 12 V}
probe: {model: sphere, radius: 25 mm, shell: 3 mm, mass: 150 g}
gun: {distance: 34 cm}
tether: {length: 55 cm}
drops:
  d1: {compression: 21 mm, distance: 34 cm}
