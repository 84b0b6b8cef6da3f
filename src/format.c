/* felds — numbers as text: the shortest decimal that reads back as the same double
 * (felds/format.h), by Grisu2 (F. Loitsch, "Printing floating-point numbers quickly and
 * accurately with integers", PLDI 2010): the value's rounding interval, scaled by a cached
 * power of ten into 64-bit integers, and the digits generated until they fall inside it.
 * Always correct (reads back exactly); shortest for nearly every double, one digit longer
 * for the rest. Some ten times faster than printf's "%.17g". */
#include "felds/format.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* A floating-point number f 2^e with a 64-bit integer significand. */
struct diy {
    uint64_t f;
    int e;
};

/* 10^k for k = -348, -340, ..., 340 (every eighth power), rounded to 64 significant bits:
 * {f, e} with 2^63 <= f < 2^64, 10^k = f 2^e to half a unit in the last place. */
static const struct diy cached[87] = {
    {0xfa8fd5a0081c0288ULL, -1220}, {0xbaaee17fa23ebf76ULL, -1193}, {0x8b16fb203055ac76ULL, -1166},
    {0xcf42894a5dce35eaULL, -1140}, {0x9a6bb0aa55653b2dULL, -1113}, {0xe61acf033d1a45dfULL, -1087},
    {0xab70fe17c79ac6caULL, -1060}, {0xff77b1fcbebcdc4fULL, -1034}, {0xbe5691ef416bd60cULL, -1007},
    {0x8dd01fad907ffc3cULL, -980},  {0xd3515c2831559a83ULL, -954},  {0x9d71ac8fada6c9b5ULL, -927},
    {0xea9c227723ee8bcbULL, -901},  {0xaecc49914078536dULL, -874},  {0x823c12795db6ce57ULL, -847},
    {0xc21094364dfb5637ULL, -821},  {0x9096ea6f3848984fULL, -794},  {0xd77485cb25823ac7ULL, -768},
    {0xa086cfcd97bf97f4ULL, -741},  {0xef340a98172aace5ULL, -715},  {0xb23867fb2a35b28eULL, -688},
    {0x84c8d4dfd2c63f3bULL, -661},  {0xc5dd44271ad3cdbaULL, -635},  {0x936b9fcebb25c996ULL, -608},
    {0xdbac6c247d62a584ULL, -582},  {0xa3ab66580d5fdaf6ULL, -555},  {0xf3e2f893dec3f126ULL, -529},
    {0xb5b5ada8aaff80b8ULL, -502},  {0x87625f056c7c4a8bULL, -475},  {0xc9bcff6034c13053ULL, -449},
    {0x964e858c91ba2655ULL, -422},  {0xdff9772470297ebdULL, -396},  {0xa6dfbd9fb8e5b88fULL, -369},
    {0xf8a95fcf88747d94ULL, -343},  {0xb94470938fa89bcfULL, -316},  {0x8a08f0f8bf0f156bULL, -289},
    {0xcdb02555653131b6ULL, -263},  {0x993fe2c6d07b7facULL, -236},  {0xe45c10c42a2b3b06ULL, -210},
    {0xaa242499697392d3ULL, -183},  {0xfd87b5f28300ca0eULL, -157},  {0xbce5086492111aebULL, -130},
    {0x8cbccc096f5088ccULL, -103},  {0xd1b71758e219652cULL, -77},   {0x9c40000000000000ULL, -50},
    {0xe8d4a51000000000ULL, -24},   {0xad78ebc5ac620000ULL, 3},     {0x813f3978f8940984ULL, 30},
    {0xc097ce7bc90715b3ULL, 56},    {0x8f7e32ce7bea5c70ULL, 83},    {0xd5d238a4abe98068ULL, 109},
    {0x9f4f2726179a2245ULL, 136},   {0xed63a231d4c4fb27ULL, 162},   {0xb0de65388cc8ada8ULL, 189},
    {0x83c7088e1aab65dbULL, 216},   {0xc45d1df942711d9aULL, 242},   {0x924d692ca61be758ULL, 269},
    {0xda01ee641a708deaULL, 295},   {0xa26da3999aef774aULL, 322},   {0xf209787bb47d6b85ULL, 348},
    {0xb454e4a179dd1877ULL, 375},   {0x865b86925b9bc5c2ULL, 402},   {0xc83553c5c8965d3dULL, 428},
    {0x952ab45cfa97a0b3ULL, 455},   {0xde469fbd99a05fe3ULL, 481},   {0xa59bc234db398c25ULL, 508},
    {0xf6c69a72a3989f5cULL, 534},   {0xb7dcbf5354e9beceULL, 561},   {0x88fcf317f22241e2ULL, 588},
    {0xcc20ce9bd35c78a5ULL, 614},   {0x98165af37b2153dfULL, 641},   {0xe2a0b5dc971f303aULL, 667},
    {0xa8d9d1535ce3b396ULL, 694},   {0xfb9b7cd9a4a7443cULL, 720},   {0xbb764c4ca7a44410ULL, 747},
    {0x8bab8eefb6409c1aULL, 774},   {0xd01fef10a657842cULL, 800},   {0x9b10a4e5e9913129ULL, 827},
    {0xe7109bfba19c0c9dULL, 853},   {0xac2820d9623bf429ULL, 880},   {0x80444b5e7aa7cf85ULL, 907},
    {0xbf21e44003acdd2dULL, 933},   {0x8e679c2f5e44ff8fULL, 960},   {0xd433179d9c8cb841ULL, 986},
    {0x9e19db92b4e31ba9ULL, 1013},  {0xeb96bf6ebadf77d9ULL, 1039},  {0xaf87023b9bf0ee6bULL, 1066},
};

static struct diy normalise(struct diy x)
{
#if defined(__GNUC__)
    int shift = __builtin_clzll(x.f);
    x.f <<= shift, x.e -= shift;
#else
    while (!(x.f & (1ULL << 63)))
        x.f <<= 1, x.e--;
#endif
    return x;
}

/* The upper 64 bits of the 128-bit product, rounded, from 32-bit halves (ISO C has no
 * 128-bit integer). */
static struct diy multiply(struct diy x, struct diy y)
{
    const uint64_t m32 = 0xffffffffu;
    uint64_t a = x.f >> 32, b = x.f & m32, c = y.f >> 32, d = y.f & m32;
    uint64_t ac = a * c, bc = b * c, ad = a * d, bd = b * d;
    uint64_t mid = (bd >> 32) + (ad & m32) + (bc & m32) + (1u << 31);
    return (struct diy){ac + (ad >> 32) + (bc >> 32) + (mid >> 32), x.e + y.e + 64};
}

/* The cached power c with -59 <= e + c.e + 64 <= -32 for a normalised exponent e, and the
 * power of ten k it stands for, so that the product's integer part has at most 32 bits. */
static struct diy cached_power(int e, int *k)
{
    double dk = (-61 - e) * 0.30102999566398114 + 347; /* log10(2) */
    int i = (int)dk;
    if (dk - i > 0.0)
        i++;
    int index = (i >> 3) + 1;
    *k = -(-348 + index * 8);
    return cached[index];
}

static const uint32_t pow10_32[] = {1,      10,      100,      1000,      10000,
                                    100000, 1000000, 10000000, 100000000, 1000000000};

static int decimal_digits(uint32_t n)
{
    int d = 1;
    while (d < 10 && n >= pow10_32[d])
        d++;
    return d;
}

/* The leading digit of p1 < 10^kappa, taken off it: one case per divisor, so that each
 * division is by a constant (a multiplication) rather than the processor's slow divide. */
static uint32_t leading_digit(uint32_t *p1, int kappa)
{
    uint32_t d;
#define DIGIT(k, pow)                                                                              \
    case k:                                                                                        \
        d = *p1 / pow##u, *p1 %= pow##u;                                                           \
        break;
    switch (kappa) {
        DIGIT(10, 1000000000)
        DIGIT(9, 100000000)
        DIGIT(8, 10000000)
        DIGIT(7, 1000000)
        DIGIT(6, 100000)
        DIGIT(5, 10000)
        DIGIT(4, 1000)
        DIGIT(3, 100)
        DIGIT(2, 10)
    default:
        d = *p1, *p1 = 0;
    }
#undef DIGIT
    return d;
}

/* Moves the last digit down while the number stays in the interval and comes closer to the
 * value (rest: the distance from the upper bound; delta: the interval's width). */
static void round_weed(char *buf, int len, uint64_t delta, uint64_t rest, uint64_t ten_kappa,
                       uint64_t wp_w)
{
    while (rest < wp_w && delta - rest >= ten_kappa &&
           (rest + ten_kappa < wp_w || wp_w - rest > rest + ten_kappa - wp_w)) {
        buf[len - 1]--;
        rest += ten_kappa;
    }
}

/* The digits of the upper bound mp until they are within delta of it; *k the exponent. */
static int digits(struct diy w, struct diy mp, uint64_t delta, char *buf, int *k)
{
    const struct diy one = {1ULL << -mp.e, mp.e};
    const uint64_t wp_w = mp.f - w.f;
    uint32_t p1 = (uint32_t)(mp.f >> -one.e);
    uint64_t p2 = mp.f & (one.f - 1);
    int kappa = decimal_digits(p1), len = 0;
    while (kappa > 0) {
        uint32_t d = leading_digit(&p1, kappa);
        if (d || len)
            buf[len++] = (char)('0' + d);
        kappa--;
        uint64_t rest = ((uint64_t)p1 << -one.e) + p2;
        if (rest <= delta) {
            *k += kappa;
            round_weed(buf, len, delta, rest, (uint64_t)pow10_32[kappa] << -one.e, wp_w);
            return len;
        }
    }
    static const uint64_t pow10_64[] = {1,
                                        10,
                                        100,
                                        1000,
                                        10000,
                                        100000,
                                        1000000,
                                        10000000,
                                        100000000,
                                        1000000000,
                                        10000000000,
                                        100000000000,
                                        1000000000000,
                                        10000000000000,
                                        100000000000000,
                                        1000000000000000,
                                        10000000000000000,
                                        100000000000000000,
                                        1000000000000000000,
                                        10000000000000000000ULL};
    for (;;) {
        p2 *= 10;
        delta *= 10;
        char d = (char)(p2 >> -one.e);
        if (d || len)
            buf[len++] = (char)('0' + d);
        p2 &= one.f - 1;
        kappa--;
        if (p2 < delta) {
            *k += kappa;
            round_weed(buf, len, delta, p2, one.f, wp_w * pow10_64[-kappa]);
            return len;
        }
    }
}

/* The shortest digits of x > 0 (finite) and the exponent: x = digits 10^k. */
static int grisu2(double x, char *buf, int *k)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    int biased = (int)(bits >> 52 & 0x7ff);
    uint64_t frac = bits & ((1ULL << 52) - 1);
    struct diy v =
        biased ? (struct diy){frac | 1ULL << 52, biased - 1075} : (struct diy){frac, -1074};
    /* the rounding interval's bounds, halfway to the neighbours (closer below a power of 2) */
    struct diy plus = normalise((struct diy){(v.f << 1) + 1, v.e - 1});
    struct diy minus = frac == 0 && biased > 1 ? (struct diy){(v.f << 2) - 1, v.e - 2}
                                               : (struct diy){(v.f << 1) - 1, v.e - 1};
    minus.f <<= minus.e - plus.e;
    minus.e = plus.e;
    int mk;
    struct diy c = cached_power(plus.e, &mk);
    struct diy w = multiply(normalise(v), c), wp = multiply(plus, c), wm = multiply(minus, c);
    wm.f++, wp.f--; /* inside the interval whatever the products' rounding */
    *k = mk;
    return digits(w, wp, wp.f - wm.f, buf, k);
}

/* digits d (len n) times 10^k as text: plain from 1e-5 to 1e17, else with an exponent. */
static int layout(const char *d, int n, int k, char *out)
{
    int point = n + k; /* the decimal point's place after the first digit's */
    char *o = out;
    if (point > 0 && point <= 17) {
        if (k >= 0) {
            memcpy(o, d, (size_t)n), o += n;
            memset(o, '0', (size_t)k), o += k;
        } else {
            memcpy(o, d, (size_t)point), o += point;
            *o++ = '.';
            memcpy(o, d + point, (size_t)(n - point)), o += n - point;
        }
    } else if (point <= 0 && point > -5) {
        *o++ = '0', *o++ = '.';
        memset(o, '0', (size_t)-point), o += -point;
        memcpy(o, d, (size_t)n), o += n;
    } else {
        *o++ = d[0];
        if (n > 1) {
            *o++ = '.';
            memcpy(o, d + 1, (size_t)(n - 1)), o += n - 1;
        }
        int e = point - 1;
        *o++ = 'e';
        if (e < 0)
            *o++ = '-', e = -e;
        if (e >= 100)
            *o++ = (char)('0' + e / 100), e %= 100, *o++ = (char)('0' + e / 10);
        else if (e >= 10)
            *o++ = (char)('0' + e / 10);
        *o++ = (char)('0' + e % 10);
    }
    *o = 0;
    return (int)(o - out);
}

int felds_format_double(double x, char out[FELDS_FORMAT_MAX])
{
    if (isnan(x))
        return (int)(strcpy(out, "nan"), 3);
    char *o = out;
    if (signbit(x))
        *o++ = '-', x = -x;
    if (isinf(x))
        return (int)(o - out) + (int)(strcpy(o, "inf"), 3);
    if (x == 0) {
        strcpy(o, "0");
        return (int)(o - out) + 1;
    }
    char d[20];
    int k, n = grisu2(x, d, &k);
    return (int)(o - out) + layout(d, n, k, o);
}

/* Clinger's fast path (W. D. Clinger, "How to read floating point numbers accurately", PLDI
 * 1990): a decimal of at most 15 significant digits m and a power of ten 10^e with |e| <= 22
 * are both exact doubles, so m 10^e or m / 10^-e is one correctly rounded operation. The
 * rest goes to strtod. */
static int fast_decimal(const char *s, double *v, char **end)
{
    static const double pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                     1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                     1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    const char *c = s;
    int negative = *c == '-';
    c += *c == '-' || *c == '+';
    uint64_t m = 0;
    int digits = 0, e = 0, any = 0;
    for (; *c >= '0' && *c <= '9'; c++, any = 1)
        if (m || *c != '0')
            m = 10 * m + (uint64_t)(*c - '0'), digits++;
    if (*c == '.')
        for (c++; *c >= '0' && *c <= '9'; c++, any = 1, e--)
            if (m || *c != '0')
                m = 10 * m + (uint64_t)(*c - '0'), digits++;
    if (!any || digits > 15)
        return 0;
    if (*c == 'e' || *c == 'E') {
        const char *x = c + 1;
        int sign = *x == '-' ? -1 : 1, ex = 0;
        x += *x == '-' || *x == '+';
        if (!(*x >= '0' && *x <= '9'))
            return 0; /* strtod's business */
        for (; *x >= '0' && *x <= '9' && ex < 1000; x++)
            ex = 10 * ex + (*x - '0');
        if (*x >= '0' && *x <= '9')
            return 0;
        e += sign * ex, c = x;
    }
    if (e < -22 || e > 22)
        return 0;
    double r = (double)m;
    r = e < 0 ? r / pow10[-e] : r * pow10[e];
    *v = negative ? -r : r;
    *end = (char *)c;
    return 1;
}

double felds_parse_double(const char *s, char **end)
{
    double v;
    char *stop;
    if (fast_decimal(s, &v, &stop)) {
        if (end)
            *end = stop;
        return v;
    }
    return strtod(s, end);
}
