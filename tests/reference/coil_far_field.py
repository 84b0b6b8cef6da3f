#!/usr/bin/env python3
"""The 50-digit references of the thick coil's field that tests/test_field.c and
tests/cli/magnetics.sh compare felds with: the winding's loops integrated over its cross-section
(each loop by the textbook K/E form, whose cancellations 50 digits outlast), and the on-axis
force on an iron sphere from the multipole series with the closed form's derivatives.
Needs Debian's python3-mpmath; the tests read the printed values, not this script."""
import mpmath as mp

mp.mp.dps = 50
MU0 = mp.mpf('1.25663706212e-6')  # CODATA 2018, as felds's FELDS_MU0


def loop(a, current, rho, z):
    if rho == 0:
        return mp.mpf(0), MU0 * current * a * a / (2 * (a * a + z * z) ** mp.mpf(1.5))
    dp, dm = (a + rho) ** 2 + z * z, (a - rho) ** 2 + z * z
    k, e = mp.ellipk(4 * a * rho / dp), mp.ellipe(4 * a * rho / dp)
    c = MU0 * current / (2 * mp.pi * mp.sqrt(dp))
    return (c * z / rho * (-k + (a * a + rho * rho + z * z) / dm * e),
            c * (k + (a * a - rho * rho - z * z) / dm * e))


def coil(a, b, length, ampere_turns, rho, z):
    j, h = ampere_turns / ((b - a) * length), length / 2
    br = j * mp.quad(lambda r, zz: loop(r, 1, rho, z - zz)[0], [a, b], [-h, h])
    bz = j * mp.quad(lambda r, zz: loop(r, 1, rho, z - zz)[1], [a, b], [-h, h])
    return br, bz


def axial_force(a, b, length, ampere_turns, radius, mu, z0, degrees=10):
    j, h = ampere_turns / ((b - a) * length), length / 2
    f = lambda u: u * (mp.asinh(b / abs(u)) - mp.asinh(a / abs(u)))
    bz = lambda z: MU0 * j / 2 * (f(z + h) - f(z - h))
    t = [mp.diff(bz, z0, k) / mp.factorial(k) for k in range(degrees + 2)]
    c = [None] + [-t[l - 1] / MU0 / l for l in range(1, degrees + 2)]
    s = sum((l + 1) * l * (mu - 1) / mp.mpf(l * mu + l + 1) * radius ** (2 * l + 1) * c[l] * c[l + 1]
            for l in range(1, degrees + 1))
    return 4 * mp.pi * MU0 * s


if __name__ == '__main__':
    a, b, length = mp.mpf('0.02'), mp.mpf('0.035'), mp.mpf('0.0264')
    print('# the FELDs coil, 1100 turns at 1.1 A: x z B_x B_z')
    for d in ['10', '100', '1000']:
        d = mp.mpf(d)
        for x, z in [(0, d), (d * mp.mpf('0.6'), d * mp.mpf('0.8')), (d, 0)]:
            br, bz = coil(a, b, length, 1210, mp.mpf(x), mp.mpf(z))
            print(mp.nstr(x, 17), mp.nstr(z, 17), mp.nstr(br, 20), mp.nstr(bz, 20))
    print('# its force on a solid 25 mm sphere of mu_r 1000 on the axis: z F_z')
    for z0 in ['1', '10', '100', '1000']:
        print(z0, mp.nstr(axial_force(a, b, length, 1210, mp.mpf('0.025'), 1000, mp.mpf(z0)), 20))
    print('# one ampere-turn, either side of 1.5 R: a b L rho z B_rho B_z')
    for a, b, length in [('0.02', '0.035', '0.0264'), ('0.0349', '0.035', '0.0264'),
                         ('0.005', '0.01', '0.2'), ('0', '0.03', '0.002')]:
        a, b, length = mp.mpf(a), mp.mpf(b), mp.mpf(length)
        big_r = mp.sqrt(b * b + length * length / 4)
        for f, angle in [('1.3', 30), ('1.5', 60), ('1.7', 90), ('3', 0)]:
            r, t = mp.mpf(f) * big_r, mp.radians(angle)
            br, bz = coil(a, b, length, 1, r * mp.sin(t), r * mp.cos(t))
            print(*(mp.nstr(v, 20) for v in (a, b, length, r * mp.sin(t), r * mp.cos(t), br, bz)))
