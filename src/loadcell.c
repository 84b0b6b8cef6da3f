/* felds — load-cell recordings in LabVIEW's measurement format and delimited text. */
#include "felds/loadcell.h"
#include "felds/units.h"
#include "felds/constants.h"
#include "felds/format.h"
#include "felds/output.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void felds_loadcell_recording_free(struct felds_loadcell_recording *rec)
{
    free(rec->t);
    free(rec->v);
    memset(rec, 0, sizeof *rec);
}

/* ---- writing ------------------------------------------------------------------------------- */

/* x in %.*g with the decimal separator LabVIEW's locale would write. */
static void put_number(FILE *f, double x, int digits, int decimal_comma)
{
    char text[64];
    snprintf(text, sizeof text, "%.*g", digits, x);
    if (decimal_comma)
        for (char *c = text; *c; c++)
            if (*c == '.')
                *c = ',';
    fputs(text, f);
}

static void per_channel(FILE *f, const char *key, const char *value, int channels)
{
    fputs(key, f);
    for (int k = 0; k < channels; k++)
        fprintf(f, "\t%s", value);
    fputs("\t\n", f);
}

int felds_loadcell_write_lvm(const char *path, const struct felds_loadcell_recording *rec,
                             int decimal_comma, const char *date_time, struct felds_error *err)
{
    if (rec->channels < 1 || rec->channels > FELDS_LOADCELL_MAX_CHANNELS || rec->n < 1)
        return felds_error_set(err, FELDS_ERR_INVALID, "a recording needs 1 to %d channels and "
                               "a sample", FELDS_LOADCELL_MAX_CHANNELS);
    struct felds_outfile of;
    int st = felds_outfile_open(&of, path, err);
    if (st != FELDS_OK)
        return st;
    FILE *f = of.fp;
    char date[16] = "", time[32] = "";
    if (date_time)
        sscanf(date_time, "%15s %31s", date, time);
    const char dec = decimal_comma ? ',' : '.';
    fprintf(f, "LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\nSeparator\tTab\n"
               "Decimal_Separator\t%c\nMulti_Headings\tNo\nX_Columns\tOne\nTime_Pref\tRelative\n"
               "Operator\tfelds\n", dec);
    if (date[0])
        fprintf(f, "Date\t%s\nTime\t%s\n", date, time);
    fprintf(f, "***End_of_Header***\t\n\t\nChannels\t%d\t\n", rec->channels);
    char samples[32], x0[64], dx[64];
    snprintf(samples, sizeof samples, "%ld", rec->n);
    per_channel(f, "Samples", samples, rec->channels);
    if (date[0]) {
        per_channel(f, "Date", date, rec->channels);
        per_channel(f, "Time", time, rec->channels);
    }
    per_channel(f, "X_Dimension", "Time", rec->channels);
    snprintf(x0, sizeof x0, "%.16E", rec->t[0]);
    snprintf(dx, sizeof dx, "%.6E", rec->n > 1 ? (rec->t[rec->n - 1] - rec->t[0]) / (rec->n - 1) : 0);
    for (char *c = x0; decimal_comma && *c; c++)
        *c = *c == '.' ? ',' : *c;
    for (char *c = dx; decimal_comma && *c; c++)
        *c = *c == '.' ? ',' : *c;
    per_channel(f, "X0", x0, rec->channels);
    per_channel(f, "Delta_X", dx, rec->channels);
    fputs("***End_of_Header***\t\nX_Value", f);
    for (int k = 0; k < rec->channels; k++)
        fprintf(f, rec->unit[k][0] ? "\t%s (%s)" : "\t%s", rec->name[k], rec->unit[k]);
    fputs("\tComment\n", f);
    for (long i = 0; i < rec->n; i++) {
        put_number(f, rec->t[i], 10, decimal_comma);
        for (int k = 0; k < rec->channels; k++) {
            fputc('\t', f);
            put_number(f, rec->v[(size_t)i * rec->channels + k], 7, decimal_comma);
        }
        fputc('\n', f);
    }
    if (ferror(f)) {
        felds_outfile_abort(&of);
        return felds_fail_file(err, path, FELDS_ERR_IO, "cannot write the recording");
    }
    return felds_outfile_commit(&of, err);
}

/* ---- reading ------------------------------------------------------------------------------- */

struct text {
    char *buf;
    char **line; /* NUL-terminated lines, without their \r\n */
    long nlines;
};

static void text_free(struct text *tx)
{
    free(tx->buf);
    free(tx->line);
}

static int text_read(const char *path, struct text *tx, struct felds_error *err)
{
    memset(tx, 0, sizeof *tx);
    FILE *f = felds_open_input(path, err);
    if (!f)
        return err->status;
    size_t cap = 1 << 16, n = 0;
    tx->buf = malloc(cap);
    for (size_t got; tx->buf && (got = fread(tx->buf + n, 1, cap - n - 1, f)) > 0;) {
        n += got;
        if (cap - n - 1 == 0) {
            char *grown = realloc(tx->buf, cap *= 2);
            if (!grown)
                free(tx->buf);
            tx->buf = grown;
        }
    }
    int bad = ferror(f);
    fclose(f);
    if (!tx->buf)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for %s", path);
    if (bad)
        return felds_fail_file(err, path, FELDS_ERR_IO, "cannot read");
    tx->buf[n] = '\0';
    long lines = 1;
    for (size_t i = 0; i < n; i++)
        lines += tx->buf[i] == '\n';
    tx->line = malloc(sizeof *tx->line * (size_t)lines);
    if (!tx->line)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for %s", path);
    for (char *p = tx->buf, *end = tx->buf + n; p < end;) {
        tx->line[tx->nlines++] = p;
        char *e = memchr(p, '\n', (size_t)(end - p));
        if (!e)
            e = end;
        *e = '\0';
        if (e > p && e[-1] == '\r')
            e[-1] = '\0';
        p = e + 1;
    }
    return FELDS_OK;
}

static int blank(const char *s)
{
    while (*s && isspace((unsigned char)*s))
        s++;
    return *s == '\0';
}

/* The fields of line (modified in place) split at sep (' ': any run of blanks); a trailing
 * empty field (LabVIEW ends rows with a tab) is dropped. */
static int split(char *line, char sep, char **field, int max)
{
    int n = 0;
    char *p = line;
    if (sep == ' ') {
        while (n < max) {
            while (*p == ' ' || *p == '\t')
                p++;
            if (!*p)
                break;
            field[n++] = p;
            while (*p && *p != ' ' && *p != '\t')
                p++;
            if (*p)
                *p++ = '\0';
        }
        return n;
    }
    for (;;) {
        if (n == max)
            return max + 1;
        field[n++] = p;
        char *e = strchr(p, sep);
        if (!e)
            break;
        *e = '\0';
        p = e + 1;
    }
    if (n > 1 && blank(field[n - 1]))
        n--;
    return n;
}

/* One number, its decimal separator a comma when decimal_comma; 0 when it is not a number. */
static int number(const char *s, int decimal_comma, double *out)
{
    char buf[64];
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        n--;
    if (n == 0 || n >= sizeof buf)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (c == ',' && decimal_comma)
            c = '.';
        else if (c == '.' && decimal_comma)
            return 0;
        buf[i] = c;
    }
    buf[n] = '\0';
    char *end;
    *out = felds_parse_double(buf, &end);
    return end == buf + n && isfinite(*out);
}

static char detect_separator(const char *line)
{
    if (strchr(line, '\t'))
        return '\t';
    if (strchr(line, ';'))
        return ';';
    /* Commas separate when the row then splits into numbers with decimal points. */
    if (strchr(line, ','))
        return strchr(line, ' ') && !strchr(line, '.') ? ' ' : ',';
    return ' ';
}

/* The unit in a column's name: "Cell 1 (V)", "F [N]", "force_N". */
static void unit_of(const char *name, char *unit, size_t n)
{
    static const char *const known[] = {"V", "mV", "N", "mN", "kg", "g", NULL};
    const char *open = strpbrk(name, "([");
    unit[0] = '\0';
    if (open) {
        const char *close = strpbrk(open + 1, ")]");
        if (close && (size_t)(close - open - 1) < n) {
            memcpy(unit, open + 1, (size_t)(close - open - 1));
            unit[close - open - 1] = '\0';
        }
        return;
    }
    const char *us = strrchr(name, '_');
    for (int k = 0; us && known[k]; k++)
        if (strcmp(us + 1, known[k]) == 0)
            snprintf(unit, n, "%s", known[k]);
}

static void trim_copy(char *dst, size_t n, const char *src)
{
    while (isspace((unsigned char)*src))
        src++;
    snprintf(dst, n, "%s", src);
    size_t len = strlen(dst);
    while (len > 0 && isspace((unsigned char)dst[len - 1]))
        dst[--len] = '\0';
}

static int fail_at(struct felds_error *err, const char *path, long line, int column, int status,
                   const char *msg)
{
    char key[32] = "";
    if (column > 0)
        snprintf(key, sizeof key, "column %d", column);
    felds_error_set(err, status, "%s", msg);
    felds_error_locate(err, path, (int)line, key[0] ? key : NULL);
    return status;
}

/* How a LabVIEW file lays out its time: X_Columns One (a time column first, the default), No
 * (none: the segment header's X0 and Delta_X give it) or Multi (a time column before every
 * channel). */
enum lvm_x { LVM_X_ONE, LVM_X_NO, LVM_X_MULTI };

struct lvm {
    enum lvm_x x;
    double x0, dx; /* LVM_X_NO: the first channel's start and step (s) */
};

/* The first value after a header line's key, in *v; 0 when there is none. */
static int header_number(const char *line, size_t key, char sep, int decimal_comma, double *v)
{
    char copy[256], *field[4];
    snprintf(copy, sizeof copy, "%s", line + key);
    return split(copy, sep, field, 3) >= 2 && number(field[1], decimal_comma, v);
}

/* Where a LabVIEW file's data begin (the line after its column names, in *names), its
 * separators and its time's layout. 0 when the text is not a LabVIEW measurement file, -1 for
 * an X_Columns felds does not know (refused, never guessed). */
static long lvm_layout(struct text *tx, char *sep, int *decimal_comma, long *names,
                       struct lvm *lv)
{
    if (tx->nlines < 1 || strncmp(tx->line[0], "LabVIEW Measurement", 19) != 0)
        return 0;
    int headers = 0;
    lv->x = LVM_X_ONE, lv->x0 = 0, lv->dx = NAN;
    for (long i = 1; i < tx->nlines; i++) {
        const char *l = tx->line[i];
        int dc = *decimal_comma > 0;
        if (strncmp(l, "Decimal_Separator", 17) == 0 && *decimal_comma < 0)
            *decimal_comma = strchr(l + 17, ',') != NULL;
        else if (strncmp(l, "Separator", 9) == 0)
            *sep = strstr(l, "Comma") ? ',' : strstr(l, "Semicolon") ? ';' : '\t';
        else if (strncmp(l, "X_Columns", 9) == 0) {
            const char *mode = l + 9 + strspn(l + 9, "\t ,;");
            if (strncmp(mode, "No", 2) == 0)
                lv->x = LVM_X_NO;
            else if (strncmp(mode, "Multi", 5) == 0)
                lv->x = LVM_X_MULTI;
            else if (strncmp(mode, "One", 3) != 0)
                return -(i + 1);
        } else if (headers == 1 && strncmp(l, "X0", 2) == 0)
            header_number(l, 0, *sep, dc, &lv->x0);
        else if (headers == 1 && strncmp(l, "Delta_X", 7) == 0)
            header_number(l, 0, *sep, dc, &lv->dx);
        else if (strncmp(l, "***End_of_Header***", 19) == 0 && ++headers == 2) {
            *names = i + 1 < tx->nlines ? i + 1 : -1;
            return i + 2;
        }
    }
    return 0;
}

/* 1 when line i starts another segment's header (LabVIEW writes one for every segment after
 * the first): from its "Channels" line to its "***End_of_Header***" and column names, which
 * *skip_to then passes. */
static int lvm_segment(struct text *tx, long i, long *skip_to)
{
    if (strncmp(tx->line[i], "Channels", 8) != 0)
        return 0;
    for (long k = i + 1; k < tx->nlines; k++)
        if (strncmp(tx->line[k], "***End_of_Header***", 19) == 0) {
            *skip_to = k + 2; /* past the column names */
            return 1;
        }
    return 0;
}

/* The first row of a delimited text, its separator and decimal comma: the first line at least
 * half of whose values are numbers, so that a row with a bad value (NaN, an overflow) is
 * still a row, refused with its line and column, and not taken for the header. The header is
 * the line before it when that line holds no number at all; lines before it are a preamble. */
static long text_layout(struct text *tx, char *sep, int *decimal_comma, long *names)
{
    long words = -1; /* the last line without a number so far */
    for (long i = 0; i < tx->nlines; i++) {
        if (blank(tx->line[i]) || tx->line[i][0] == '#')
            continue;
        char copy[4096], *field[FELDS_LOADCELL_MAX_CHANNELS + 2];
        snprintf(copy, sizeof copy, "%s", tx->line[i]);
        char s = detect_separator(copy);
        int dc = *decimal_comma >= 0 ? *decimal_comma : s != ',' && strchr(copy, ',') != NULL;
        int n = split(copy, s, field, FELDS_LOADCELL_MAX_CHANNELS + 1), numbers = 0;
        /* a line of too many values counts by the values split off (read_rows refuses it) */
        int split_off = n < FELDS_LOADCELL_MAX_CHANNELS + 1 ? n : FELDS_LOADCELL_MAX_CHANNELS + 1;
        for (int k = 0; k < split_off; k++) {
            double x;
            numbers += number(field[k], dc, &x);
        }
        if (n > 0 && 2 * numbers >= n && numbers > 0) {
            *sep = s, *decimal_comma = dc;
            *names = words == i - 1 ? words : -1;
            return i;
        }
        if (numbers == 0)
            words = i;
    }
    return -1;
}

/* The rows from line `first` on: the first column the time, or, with rate > 0, none (sample k
 * at start + k / rate). In a LabVIEW file (lvm) later segments' headers are passed over. */
static int read_rows(struct text *tx, const char *path, long first, char sep, int decimal_comma,
                     double rate, double start, int lvm, struct felds_loadcell_recording *rec,
                     struct felds_error *err)
{
    int has_time = !(rate > 0), ncols = -1;
    long cap = 0;
    for (long i = first; i < tx->nlines; i++) {
        if (blank(tx->line[i]) || tx->line[i][0] == '#')
            continue;
        long next;
        if (lvm && lvm_segment(tx, i, &next)) {
            i = next - 1;
            continue;
        }
        char *field[FELDS_LOADCELL_MAX_CHANNELS + 3];
        int n = split(tx->line[i], sep, field, FELDS_LOADCELL_MAX_CHANNELS + 2);
        if (n > FELDS_LOADCELL_MAX_CHANNELS + has_time)
            return fail_at(err, path, i + 1, 0, FELDS_ERR_SYNTAX, "more channels than felds reads");
        if (ncols < 0) {
            ncols = n;
            rec->channels = n - has_time;
            if (rec->channels < 1)
                return fail_at(err, path, i + 1, 0, FELDS_ERR_SYNTAX,
                               "a row needs a time and a channel");
            cap = (tx->nlines - first) + 1;
            rec->t = malloc(sizeof(double) * (size_t)cap);
            rec->v = malloc(sizeof(double) * (size_t)cap * rec->channels);
            if (!rec->t || !rec->v)
                return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for %s", path);
        } else if (n != ncols) {
            char msg[96];
            snprintf(msg, sizeof msg, "a row of %d values where the first had %d", n, ncols);
            return fail_at(err, path, i + 1, 0, FELDS_ERR_SYNTAX, msg);
        }
        double row[FELDS_LOADCELL_MAX_CHANNELS + 1];
        for (int k = 0; k < n; k++)
            if (!number(field[k], decimal_comma, &row[k]))
                return fail_at(err, path, i + 1, k + 1, FELDS_ERR_SYNTAX, "not a number");
        double t = has_time ? row[0] : start + rec->n / rate;
        if (rec->n > 0 && !(t > rec->t[rec->n - 1]))
            return fail_at(err, path, i + 1, 1, FELDS_ERR_INVALID, "the time does not increase");
        rec->t[rec->n] = t;
        memcpy(rec->v + (size_t)rec->n * rec->channels, row + has_time,
               sizeof(double) * rec->channels);
        rec->n++;
    }
    if (rec->n == 0)
        return felds_fail_file(err, path, FELDS_ERR_INVALID, "no samples");
    return FELDS_OK;
}

/* The time column's unit from its name ("t_ms", "Time (s)", "time"): its scale to seconds in
 * *scale (1 when the name gives none); FELDS_ERR_UNIT when it names a unit of another kind. */
static int time_unit(const char *name, double *scale, struct felds_error *err)
{
    char unit[32] = "";
    const char *open = strpbrk(name, "([");
    const char *us = strrchr(name, '_');
    if (open) {
        size_t n = strcspn(open + 1, ")]");
        snprintf(unit, sizeof unit, "%.*s", (int)n, open + 1);
    } else if (us) {
        snprintf(unit, sizeof unit, "%s", us + 1);
    }
    struct felds_unit u, seconds;
    *scale = 1.0;
    if (!unit[0] || felds_unit_parse(unit, &u, NULL) != FELDS_OK)
        return FELDS_OK; /* a name without a unit: seconds */
    felds_unit_parse("s", &seconds, NULL);
    if (!felds_unit_same_dimension(&u, &seconds))
        return felds_error_set(err, FELDS_ERR_UNIT,
                               "the time column '%s' names a unit that is not a time", name);
    *scale = u.scale;
    return FELDS_OK;
}

/* The times in seconds, by the unit in the name of the first column of the header line. */
static int scale_time(const char *header, char sep, struct felds_loadcell_recording *rec,
                      struct felds_error *err)
{
    char line[4096], name[FELDS_LOADCELL_NAME_MAX], *field[FELDS_LOADCELL_MAX_CHANNELS + 3];
    snprintf(line, sizeof line, "%s", header);
    if (split(line, sep, field, FELDS_LOADCELL_MAX_CHANNELS + 2) < 1)
        return FELDS_OK;
    trim_copy(name, sizeof name, field[0]);
    double scale;
    int st = time_unit(name, &scale, err);
    for (long i = 0; st == FELDS_OK && scale != 1.0 && i < rec->n; i++)
        rec->t[i] *= scale;
    return st;
}

static void read_names(char *line, char sep, int has_time, struct felds_loadcell_recording *rec)
{
    char *field[FELDS_LOADCELL_MAX_CHANNELS + 3];
    int n = line ? split(line, sep, field, FELDS_LOADCELL_MAX_CHANNELS + 2) : 0;
    for (int k = 0; k < rec->channels; k++) {
        if (k + has_time < n)
            trim_copy(rec->name[k], sizeof rec->name[k], field[k + has_time]);
        else
            snprintf(rec->name[k], sizeof rec->name[k], "channel %d", k + 1);
        unit_of(rec->name[k], rec->unit[k], sizeof rec->unit[k]);
    }
}

/* X_Columns Multi: the columns read as channels alternate a channel and the next one's time
 * (time, Y1, X2, Y2, X3, Y3): the Y columns kept as the channels, each X checked against the
 * first column's time, since felds reads one clock. */
static int one_clock(struct felds_loadcell_recording *rec, const char *path,
                     struct felds_error *err)
{
    int read = rec->channels, kept = (read + 1) / 2;
    if (read % 2 == 0)
        return felds_fail_file(err, path, FELDS_ERR_SYNTAX,
                               "X_Columns Multi: the columns do not alternate time and channel");
    for (long i = 0; i < rec->n; i++) {
        const double *row = rec->v + (size_t)i * read;
        for (int j = 1; j < kept; j++)
            if (fabs(row[2 * j - 1] - rec->t[i]) > 1e-9 * fmax(1.0, fabs(rec->t[i])))
                return felds_fail_file(err, path, FELDS_ERR_INVALID,
                                       "X_Columns Multi: the channels' times differ; felds "
                                       "reads one clock for all");
        double *out = rec->v + (size_t)i * kept;
        for (int j = 0; j < kept; j++)
            out[j] = row[2 * j];
    }
    for (int j = 0; j < kept; j++) {
        memmove(rec->name[j], rec->name[2 * j], sizeof rec->name[j]);
        memmove(rec->unit[j], rec->unit[2 * j], sizeof rec->unit[j]);
    }
    rec->channels = kept;
    return FELDS_OK;
}

int felds_loadcell_read(const char *path, const struct felds_loadcell_read_options *opt,
                        struct felds_loadcell_recording *rec, struct felds_error *err)
{
    static const struct felds_loadcell_read_options defaults = {-1, 0};
    if (!opt)
        opt = &defaults;
    memset(rec, 0, sizeof *rec);
    struct text tx;
    int st = text_read(path, &tx, err);
    char sep = '\t';
    int decimal_comma = opt->decimal_comma;
    struct lvm lv = {LVM_X_ONE, 0, NAN};
    long names = -1,
         first = st == FELDS_OK ? lvm_layout(&tx, &sep, &decimal_comma, &names, &lv) : 0;
    int lvm = first != 0;
    if (st == FELDS_OK && first < 0) {
        st = fail_at(err, path, -first, 0, FELDS_ERR_SYNTAX,
                     "X_Columns: felds reads No, One or Multi");
    } else if (st == FELDS_OK && first == 0) {
        first = text_layout(&tx, &sep, &decimal_comma, &names);
        if (first < 0)
            st = felds_fail_file(err, path, FELDS_ERR_INVALID, "no rows of numbers");
    }
    if (decimal_comma < 0)
        decimal_comma = 0;
    double rate = opt->rate, start = 0;
    if (st == FELDS_OK && lvm && lv.x == LVM_X_NO) { /* the time from the segment's header */
        if (!(lv.dx > 0))
            st = felds_fail_file(err, path, FELDS_ERR_SYNTAX,
                                 "X_Columns No needs the segment's Delta_X");
        rate = 1.0 / lv.dx, start = lv.x0;
    }
    /* The names' line is split after the rows: both split in place, and rows come first. */
    char names_copy[4096] = "";
    if (st == FELDS_OK && names >= 0)
        snprintf(names_copy, sizeof names_copy, "%s", tx.line[names]);
    if (st == FELDS_OK)
        st = read_rows(&tx, path, first, sep, decimal_comma, rate, start, lvm, rec, err);
    if (st == FELDS_OK && names >= 0 && !(rate > 0) &&
        (st = scale_time(names_copy, sep, rec, err)) != FELDS_OK)
        felds_error_locate(err, path, (int)names + 1, "column 1");
    if (st == FELDS_OK)
        read_names(names >= 0 ? names_copy : NULL, sep, !(rate > 0), rec);
    if (st == FELDS_OK && lvm && lv.x == LVM_X_MULTI)
        st = one_clock(rec, path, err);
    text_free(&tx);
    if (st != FELDS_OK)
        felds_loadcell_recording_free(rec);
    return st;
}

/* ---- units ---------------------------------------------------------------------------------- */

int felds_loadcell_to_newtons(struct felds_loadcell_recording *rec, double newtons_per_volt,
                              struct felds_error *err)
{
    static const struct {
        const char *unit;
        double per_volt, scale; /* newtons = value (per_volt ? newtons_per_volt : 1) scale */
    } units[] = {{"", 1, 1},   {"V", 1, 1},        {"mV", 1, 1e-3},        {"N", 0, 1},
                 {"mN", 0, 1e-3}, {"kg", 0, FELDS_G0}, {"g", 0, 1e-3 * FELDS_G0}};
    for (int k = 0; k < rec->channels; k++) {
        size_t u = 0;
        while (u < sizeof units / sizeof units[0] && strcmp(units[u].unit, rec->unit[k]) != 0)
            u++;
        if (u == sizeof units / sizeof units[0]) {
            felds_error_set(err, FELDS_ERR_UNIT, "channel %d ('%s'): unit '%s' is not V, mV, N, "
                            "mN, kg or g", k + 1, rec->name[k], rec->unit[k]);
            return FELDS_ERR_UNIT;
        }
        double f = (units[u].per_volt ? newtons_per_volt : 1) * units[u].scale;
        for (long i = 0; i < rec->n; i++)
            rec->v[(size_t)i * rec->channels + k] *= f;
        snprintf(rec->unit[k], sizeof rec->unit[k], "N");
    }
    return FELDS_OK;
}

/* ---- analysis ------------------------------------------------------------------------------- */

void felds_loadcell_options_default(struct felds_loadcell_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->window[0] = opt->window[1] = NAN;
    opt->zero_pad = 4;
    opt->f_min = 2;
    opt->f_max = NAN;
    opt->probe_mass = opt->cell_stiffness = NAN;
}

/* What the analysis of one recording works on. */
struct signal {
    const double *t;
    long n;
    double rate;
    const double *x; /* read every stride doubles */
    long stride;
};

static double at(const struct signal *s, long i)
{
    return s->x[i * s->stride];
}

/* The first sample at or after t, within [0, n]; 0 for a time not found (NaN). */
static long index_at(const struct signal *s, double t)
{
    double i = ceil((t - s->t[0]) * s->rate - 1e-9);
    return !(i > 0) ? 0 : i > (double)s->n ? s->n : (long)i;
}

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The noise's rms from the first differences of the first samples (before anything
 * happens, in a drop): the median of their magnitude, scaled for a normal noise. */
static double noise_rms(const struct signal *s)
{
    long m = s->n - 1 < (long)(0.5 * s->rate) ? s->n - 1 : (long)(0.5 * s->rate);
    if (m < 4)
        return 0;
    double *d = malloc(sizeof(double) * (size_t)m);
    if (!d)
        return 0;
    for (long i = 0; i < m; i++)
        d[i] = fabs(at(s, i + 1) - at(s, i));
    qsort(d, (size_t)m, sizeof *d, compare_doubles);
    double median = d[m / 2];
    free(d);
    return 1.4826 * median / sqrt(2.0);
}

static int uniform_rate(const struct felds_loadcell_recording *rec, double *rate,
                        struct felds_error *err)
{
    if (rec->n < FELDS_LOADCELL_MIN_SAMPLES)
        return felds_error_set(err, FELDS_ERR_INVALID, "a recording to analyse needs %d samples "
                               "(this one has %ld)", FELDS_LOADCELL_MIN_SAMPLES, rec->n);
    if (!(rec->t[rec->n - 1] - rec->t[0] >= 0.5))
        return felds_error_set(err, FELDS_ERR_INVALID, "a recording to analyse needs 0.5 s");
    double dt = (rec->t[rec->n - 1] - rec->t[0]) / (rec->n - 1);
    for (long i = 1; i < rec->n; i++)
        if (fabs(rec->t[i] - rec->t[i - 1] - dt) > 0.01 * dt)
            return felds_error_set(err, FELDS_ERR_INVALID, "sample %ld: the samples are not "
                                   "evenly spaced (%.6g s against %.6g s)", i + 1,
                                   rec->t[i] - rec->t[i - 1], dt);
    *rate = 1 / dt;
    return FELDS_OK;
}

/* The mean of the first half second (the 1 g preload, in a drop). */
static double baseline(const struct signal *s)
{
    long m = s->n / 4 < (long)(0.5 * s->rate) ? s->n / 4 : (long)(0.5 * s->rate);
    double sum = 0;
    for (long i = 0; i < m; i++)
        sum += at(s, i);
    return m > 0 ? sum / m : 0;
}

/* The onset of a departure from level in direction dir (+1 up, -1 down) that passes
 * level + dir depth at sample cross. A step in the load (the 1 g preload let go) starts the
 * cells' force as 1 - cos(w (t - t0)): near its onset sqrt(|F - level|) grows linearly with
 * t - t0, and t0 is where the line through the samples between `floor` and depth / 5 past
 * the level meets zero. A load that rises over a time of its own (the capsule's
 * deceleration), or reaches the cells through a damper, starts as another power: with
 * free_power, |F - level|^(1/p) is taken for p from 1 to 4, and the p whose line fits best
 * (the largest R^2) gives t0; half the span of t0 over the powers whose lines leave at most
 * twice the best's unexplained share joins its sigma (the shape of the rise is not known). */
static void onset(const struct signal *s, long cross, double level, double dir, double depth,
                  double floor, int free_power, struct felds_loadcell_event *ev)
{
    long first = cross; /* the samples used: (first, cross] within [floor, depth / 5] */
    while (first >= 0 && dir * (at(s, first) - level) >= floor)
        first--;
    double best_r2 = -INFINITY, t_ref = s->t[cross], fits[64][2], var_best = 0;
    int nfits = 0;
    ev->found = 1;
    for (double p = free_power ? 1 : 2; p <= (free_power ? 4.0001 : 2); p += 0.05) {
        double st = 0, sy = 0, stt = 0, sty = 0, syy = 0;
        int m = 0;
        for (long j = first + 1; j <= cross; j++) {
            double d = dir * (at(s, j) - level);
            if (d > 0.2 * depth)
                continue;
            double tt = s->t[j] - t_ref, y = pow(d, 1 / p);
            st += tt, sy += y, stt += tt * tt, sty += tt * y, syy += y * y;
            m++;
        }
        double sxx = stt - st * st / (m ? m : 1), syy_c = syy - sy * sy / (m ? m : 1);
        if (m < 2 || !(sxx > 0)) { /* one sample on the way: it, less half a step */
            ev->t = s->t[first + 1] - 0.5 / s->rate, ev->sigma = 0.5 / s->rate;
            return;
        }
        double a = (sty - st * sy / m) / sxx, b = (sy - a * st) / m;
        double sse = fmax(0, syy - b * sy - a * sty), r2 = syy_c > 0 ? 1 - sse / syy_c : 1;
        double t0 = -b / a;
        if (nfits < 64)
            fits[nfits][0] = r2, fits[nfits++][1] = t0;
        if (!(r2 > best_r2))
            continue;
        best_r2 = r2;
        double var = m > 2 ? sse / (m - 2) : 0, mean_t = st / m;
        /* the intercept's variance where the line meets zero */
        var_best = var / (a * a) * (1.0 / m + (t0 - mean_t) * (t0 - mean_t) / sxx);
        ev->t = t_ref + t0;
    }
    double lo = ev->t - t_ref, hi = lo;
    for (int i = 0; i < nfits; i++)
        if (1 - fits[i][0] <= 2 * (1 - best_r2))
            lo = fmin(lo, fits[i][1]), hi = fmax(hi, fits[i][1]);
    /* and the rounding to samples */
    ev->sigma = sqrt(var_best + 0.25 * (hi - lo) * (hi - lo) + 1 / (12 * s->rate * s->rate));
}

/* The release: the preload falls away; its onset from the sample where half is gone. */
static void find_release(const struct signal *s, double preload, double noise,
                         struct felds_loadcell_event *ev)
{
    memset(ev, 0, sizeof *ev);
    double p = fabs(preload), dir = preload > 0 ? -1 : 1;
    if (!(p > 20 * noise))
        return;
    long half = (long)(0.5 * s->rate) < s->n / 4 ? (long)(0.5 * s->rate) : s->n / 4;
    while (half < s->n && dir * (at(s, half) - preload) <= 0.5 * p)
        half++;
    if (half < s->n)
        onset(s, half, preload, dir, p, 6 * noise, 0, ev);
}

/* The deceleration: the cells held at the largest force of the recording for 10 ms or more;
 * its onset from the sample where the force passed half of that, against the level of the
 * 20 ms before. */
static void find_deceleration(const struct signal *s, long from, double noise,
                              struct felds_loadcell_event *ev)
{
    memset(ev, 0, sizeof *ev);
    double top = 0;
    for (long i = from; i < s->n; i++)
        top = fabs(at(s, i)) > fabs(top) ? at(s, i) : top;
    long hold = (long)ceil(0.01 * s->rate), before = (long)ceil(0.02 * s->rate);
    double dir = top > 0 ? 1 : -1;
    for (long i = from; i < s->n && top != 0; i++) {
        if (dir * at(s, i) < 0.95 * fabs(top))
            continue;
        long j = i;
        while (j < s->n && j - i < hold && dir * at(s, j) >= 0.9 * fabs(top))
            j++;
        if (j - i < hold && j < s->n)
            continue; /* a spike, not the end stops */
        long k = i;
        while (k > from && dir * at(s, k - 1) >= 0.5 * fabs(top))
            k--;
        long a = k - before < from ? from : k - before, b = k - before / 2 > a ? k - before / 2 : k;
        double level = 0, spread = 0;
        for (long q = a; q < b; q++)
            level += at(s, q) / (b - a);
        for (long q = a; q < b; q++)
            spread += (at(s, q) - level) * (at(s, q) - level) / (b - a);
        onset(s, k, level, dir, fabs(top - level), fmax(6 * noise, 3 * sqrt(spread)), 1, ev);
        return;
    }
}

/* The impact: the cells' acceleration (the second difference) jumps when the probe's
 * momentum reaches the magnet, to 10 times its rms over 50 ms that end a little before (so
 * that the rise itself does not raise the bar) and 10 times the noise's; what follows must
 * stay livelier than what came before (not a lone spike). */
static double second_difference(const struct signal *s, long i)
{
    return at(s, i + 1) - 2 * at(s, i) + at(s, i - 1);
}

static void find_impact(const struct signal *s, long from, long to, double noise,
                        struct felds_loadcell_event *ev)
{
    memset(ev, 0, sizeof *ev);
    long w = (long)(0.05 * s->rate);
    w = w < 8 ? 8 : w;
    long lag = w / 5 + 2; /* the reference is [i - lag - w, i - lag) */
    if (from < w + lag + 1)
        from = w + lag + 1;
    double sum = 0, floor_dd = 10 * sqrt(6.0) * noise;
    for (long i = from - lag - w; i < from - lag; i++)
        sum += second_difference(s, i) * second_difference(s, i);
    for (long i = from; i + 1 < to; i++) {
        double dd = second_difference(s, i), rms = sqrt(fmax(sum, 0) / w);
        if (fabs(dd) > 10 * rms && fabs(dd) > floor_dd) {
            double after = 0;
            long m = 0;
            for (long j = i; j + 1 < to && j < i + lag; j++, m++)
                after += second_difference(s, j) * second_difference(s, j);
            if (m > 0 && sqrt(after / m) > 3 * rms) {
                /* back to where the rise began: the threshold is met a few samples in */
                while (i > from && fabs(second_difference(s, i - 1)) > 3 * rms)
                    i--;
                ev->found = 1;
                ev->t = s->t[i];
                ev->sigma = 1 / s->rate;
                return;
            }
        }
        double in = second_difference(s, i - lag), out = second_difference(s, i - lag - w);
        sum += in * in - out * out;
    }
}

/* ---- a slow impact: the ringing's extrapolation, and the departure from it ---------------- */

/* A slow probe's impulse reaches the cells through the dampers and the plate: their force
 * bends away from the ringing as t^2 or t^3, never a jump that the second difference sees.
 * So the ringing of the last 0.1 s is fitted (a quadratic, and each of the strongest modes as
 * cos and sin with amplitudes that may drift as quadratics: a decay to third order),
 * extrapolated over the next blocks of 2 ms, and the impact is where the cells leave that
 * extrapolation, three blocks running, by PREDICT_BAR times the block's noise (with the
 * extrapolation's own error, and how far the same extrapolation missed just before). Its
 * onset is then placed by fitting the
 * departure as a cubic in (t - t0) that starts at t0, and its sigma read where that fit's
 * squares grow by one noise variance. */
#define PREDICT_MODES 3
#define PREDICT_TERMS (3 + 6 * PREDICT_MODES)
#define PREDICT_WINDOW 0.1 /* s fitted */
#define PREDICT_BLOCK 2e-3 /* s a block */
#define PREDICT_BAR 8.0
#define PREDICT_SPAN 30.0 /* s after the search's start that are searched (a drop's or a
                             parabola's microgravity): each 2 ms costs two fits */

struct ringing {
    double omega[PREDICT_MODES]; /* rad/s */
    int modes, terms;
    double beta[PREDICT_TERMS];
    double L[PREDICT_TERMS][PREDICT_TERMS]; /* Cholesky factor of the normal equations */
    double t_end, rms; /* the fitted window's end (s); its residuals' rms */
};

/* The model's terms at time t: u in window lengths from the window's end. */
static void ringing_basis(const struct ringing *m, double t, double *phi)
{
    double u = (t - m->t_end) / PREDICT_WINDOW, tau = t - m->t_end;
    int j = 0;
    phi[j++] = 1, phi[j++] = u, phi[j++] = u * u;
    for (int k = 0; k < m->modes; k++) {
        double c = cos(m->omega[k] * tau), sn = sin(m->omega[k] * tau);
        phi[j++] = c, phi[j++] = sn, phi[j++] = u * c, phi[j++] = u * sn;
        phi[j++] = u * u * c, phi[j++] = u * u * sn;
    }
}

static double ringing_at(const struct ringing *m, double t)
{
    double phi[PREDICT_TERMS], x = 0;
    ringing_basis(m, t, phi);
    for (int j = 0; j < m->terms; j++)
        x += m->beta[j] * phi[j];
    return x;
}

/* Least squares of the samples [a, b) on the model's terms (Cholesky of the normal
 * equations, a whisper of ridge for a mode the window cannot tell from another): 0, or -1. */
static int ringing_fit(const struct signal *s, long a, long b, struct ringing *m)
{
    enum { T = PREDICT_TERMS };
    double (*A)[T] = m->L, y[T] = {0}, phi[T];
    memset(m->L, 0, sizeof m->L);
    int n = m->terms = 3 + 6 * m->modes;
    m->t_end = s->t[b - 1];
    for (long i = a; i < b; i++) {
        ringing_basis(m, s->t[i], phi);
        for (int p = 0; p < n; p++) {
            y[p] += phi[p] * at(s, i);
            for (int q = 0; q <= p; q++)
                A[p][q] += phi[p] * phi[q];
        }
    }
    double trace = 0;
    for (int p = 0; p < n; p++)
        trace += A[p][p];
    for (int p = 0; p < n; p++) {
        A[p][p] += 1e-12 * trace;
        for (int q = 0; q <= p; q++) {
            double sum = A[p][q];
            for (int k = 0; k < q; k++)
                sum -= A[p][k] * A[q][k];
            if (p == q) {
                if (!(sum > 0))
                    return -1;
                A[p][p] = sqrt(sum);
            } else {
                A[p][q] = sum / A[q][q];
            }
        }
    }
    for (int p = 0; p < n; p++) { /* L z = y, then L' beta = z */
        double sum = y[p];
        for (int k = 0; k < p; k++)
            sum -= A[p][k] * y[k];
        y[p] = sum / A[p][p];
    }
    for (int p = n - 1; p >= 0; p--) {
        double sum = y[p];
        for (int k = p + 1; k < n; k++)
            sum -= A[k][p] * m->beta[k];
        m->beta[p] = sum / A[p][p];
    }
    double r2 = 0;
    for (long i = a; i < b; i++) {
        double r = at(s, i) - ringing_at(m, s->t[i]);
        r2 += r * r;
    }
    m->rms = sqrt(r2 / (double)(b - a > n ? b - a - n : 1));
    return 0;
}

/* The variance, in units of the noise's, of the extrapolation's mean over samples [a, b):
 * phi' (Phi' Phi)^-1 phi of the block's mean terms, through the Cholesky factor. */
static double ringing_spread(const struct signal *s, const struct ringing *m, long a, long b)
{
    double phi[PREDICT_TERMS], mean[PREDICT_TERMS] = {0}, v = 0;
    for (long i = a; i < b; i++) {
        ringing_basis(m, s->t[i], phi);
        for (int p = 0; p < m->terms; p++)
            mean[p] += phi[p] / (double)(b - a);
    }
    for (int p = 0; p < m->terms; p++) { /* L z = mean */
        double sum = mean[p];
        for (int k = 0; k < p; k++)
            sum -= m->L[p][k] * mean[k];
        mean[p] = sum / m->L[p][p];
        v += mean[p] * mean[p];
    }
    return v;
}

/* The strongest modes of [from, to) (Hz from 5 up to 40 % of the rate) into m->omega. */
static void ringing_modes(const struct signal *s, long from, long to, struct ringing *m)
{
    m->modes = 0;
    struct felds_spectrum sp;
    struct felds_spectrum_options so = {felds_window_hann, 0, 0, 4};
    if (to - from < 64 || felds_spectrum_compute(s->x + from * s->stride, to - from, s->stride,
                                                 s->rate, &so, &sp, NULL) != FELDS_OK)
        return;
    struct felds_peak p[PREDICT_MODES];
    m->modes = felds_spectrum_peaks(&sp, 5, 0.4 * s->rate, 6, p, PREDICT_MODES);
    for (int k = 0; k < m->modes; k++)
        m->omega[k] = 2 * FELDS_PI * p[k].frequency;
    felds_spectrum_free(&sp);
}

/* The squares left when the departure d over [a, b), turned to rise (sign), is fitted as
 * A1 tau + A2 tau^2 + A3 tau^3 with tau = t - t0 (0 before t0) and every A >= 0: the first
 * terms of a causal response to an impulse, growing from t0 (without the signs, a cubic
 * that starts early and small fits as well, and t0 is lost). Every subset of the terms is
 * tried, least squares on each. */
static double onset_squares(const struct signal *s, const struct ringing *m, long a, long b,
                            double t0, int sign)
{
    double A[3][3] = {{0}}, y[3] = {0}, dd = 0;
    for (long i = a; i < b; i++) {
        double d = sign * (at(s, i) - ringing_at(m, s->t[i])), tau = (s->t[i] - t0) * 1e3;
        dd += d * d;
        if (tau <= 0)
            continue;
        double f[3] = {tau, tau * tau, tau * tau * tau}; /* tau in ms keeps them alike */
        for (int p = 0; p < 3; p++) {
            y[p] += f[p] * d;
            for (int q = 0; q < 3; q++)
                A[p][q] += f[p] * f[q];
        }
    }
    double best = dd;
    for (int set = 1; set < 8; set++) {
        int idx[3], n = 0;
        for (int p = 0; p < 3; p++)
            if (set & (1 << p))
                idx[n++] = p;
        double M[3][4];
        for (int r = 0; r < n; r++) {
            for (int c = 0; c < n; c++)
                M[r][c] = A[idx[r]][idx[c]];
            M[r][n] = y[idx[r]];
        }
        int ok = 1;
        for (int c = 0; c < n && ok; c++) { /* Gauss-Jordan */
            if (!(M[c][c] > 0)) {
                ok = 0;
                break;
            }
            for (int r = 0; r < n; r++)
                if (r != c) {
                    double f = M[r][c] / M[c][c];
                    for (int k = c; k <= n; k++)
                        M[r][k] -= f * M[c][k];
                }
        }
        double fit = 0;
        for (int c = 0; c < n && ok; c++) {
            double x = M[c][n] / M[c][c];
            ok = x >= 0;
            fit += x * y[idx[c]];
        }
        if (ok && dd - fit < best)
            best = dd - fit;
    }
    return best;
}

/* The onset within [a, b): t0 on a grid of a tenth of a sample, the least squares of
 * onset_squares; sigma from the span of t0 whose squares stay within one noise variance.
 * b > a. */
static void onset_of(const struct signal *s, const struct ringing *m, long a, long b,
                     struct felds_loadcell_event *ev)
{
    double best = INFINITY, t_best = NAN, lo = INFINITY, hi = -INFINITY;
    double var = m->rms * m->rms, dt = 1 / s->rate;
    long steps = 10 * (b - a);
    double *sse = malloc(sizeof *sse * (size_t)steps);
    if (!sse)
        return;
    int sign = at(s, b - 1) - ringing_at(m, s->t[b - 1]) < 0 ? -1 : 1;
    for (long g = 0; g < steps; g++) {
        sse[g] = onset_squares(s, m, a, b, s->t[a] + g * 0.1 * dt, sign);
        if (sse[g] < best)
            best = sse[g], t_best = s->t[a] + g * 0.1 * dt;
    }
    for (long g = 0; g < steps; g++)
        if (sse[g] <= best + var) {
            double t0 = s->t[a] + g * 0.1 * dt;
            lo = fmin(lo, t0), hi = fmax(hi, t0);
        }
    free(sse);
    ev->found = 1;
    ev->t = t_best;
    ev->sigma = fmax(0.5 * (hi - lo), dt / sqrt(12.0));
}

static void find_slow_impact(const struct signal *s, long from, long to,
                             struct felds_loadcell_event *ev)
{
    memset(ev, 0, sizeof *ev);
    long w = (long)(PREDICT_WINDOW * s->rate), blk = (long)ceil(PREDICT_BLOCK * s->rate);
    blk = blk < 4 ? 4 : blk;
    long span = from + (long)(PREDICT_SPAN * s->rate);
    to = to < span ? to : span;
    if (to - from < w + 3 * blk)
        return;
    struct ringing m;
    ringing_modes(s, from, to, &m);
    for (long i = from + w + 3 * blk; i + 3 * blk <= to; i += blk) {
        /* how well the ringing is foretold here: the same extrapolation, three blocks back,
         * over the samples since (a ringing the model does not quite hold, as one that
         * touches the cells' stops, misses by more than the noise) */
        if (ringing_fit(s, i - 3 * blk - w, i - 3 * blk, &m) != 0)
            return;
        double miss = 0;
        for (long j = i - 3 * blk; j < i; j++) {
            double d = at(s, j) - ringing_at(&m, s->t[j]);
            miss += d * d / (3.0 * blk);
        }
        if (ringing_fit(s, i - w, i, &m) != 0)
            return;
        double unheld = fmax(0, miss - m.rms * m.rms);
        /* a block's mean departure, against its noise, the extrapolation's error and that */
        int sign = 0, run = 0;
        for (int b = 0; b < 3; b++) {
            long j0 = i + b * blk;
            double var = m.rms * m.rms * (1.0 / blk + ringing_spread(s, &m, j0, j0 + blk));
            double bar = PREDICT_BAR * sqrt(var + unheld);
            double mean = 0;
            for (long j = i + b * blk; j < i + (b + 1) * blk; j++)
                mean += at(s, j) - ringing_at(&m, s->t[j]);
            mean /= blk;
            int sg = mean > bar ? 1 : mean < -bar ? -1 : 0;
            if (sg == 0 || (sign != 0 && sg != sign))
                break;
            sign = sg, run++;
        }
        if (run < 3)
            continue;
        /* the onset, from the ringing fitted before the block ahead of the first one that
         * departs (the departure may begin anywhere in that one, too small to show) */
        long a = i - 3 * blk;
        if (ringing_fit(s, a - w, a, &m) != 0)
            return;
        /* only the rise's beginning, where the first terms hold: to 30 noise */
        long b = a;
        while (b < i + 3 * blk && fabs(at(s, b) - ringing_at(&m, s->t[b])) < 30 * m.rms)
            b++;
        b = b < a + 4 ? a + 4 : b;
        onset_of(s, &m, a, b, ev);
        return;
    }
}

/* ---- close modes: damped sinusoids fitted together ------------------------------------- */

/* c + sum_k exp(-sigma_k tau) (P_k cos w_k tau + Q_k sin w_k tau): the parameters in that
 * order, [c, P, Q, sigma, w, P, Q, sigma, w], tau from t0. */
enum { MODES_MAX = 2, MODE_PARAMS = 1 + 4 * MODES_MAX };

static double modes_at(const double *q, int k, double tau, double *grad)
{
    double x = q[0];
    if (grad)
        grad[0] = 1;
    for (int m = 0; m < k; m++) {
        const double *p = q + 1 + 4 * m;
        double e = exp(-p[2] * tau), c = cos(p[3] * tau), sn = sin(p[3] * tau);
        double osc = e * (p[0] * c + p[1] * sn);
        x += osc;
        if (grad) {
            double *g = grad + 1 + 4 * m;
            g[0] = e * c, g[1] = e * sn, g[2] = -tau * osc, g[3] = tau * e * (p[1] * c - p[0] * sn);
        }
    }
    return x;
}

/* The normal equations of the fit at q over [a, b): A (lower half) and g; the squares. */
static double modes_normal(const struct signal *s, long a, long b, int k, const double *q,
                           double A[MODE_PARAMS][MODE_PARAMS], double *g)
{
    int n = 1 + 4 * k;
    double grad[MODE_PARAMS], sse = 0;
    memset(A, 0, sizeof(double) * MODE_PARAMS * MODE_PARAMS);
    memset(g, 0, sizeof(double) * MODE_PARAMS);
    for (long i = a; i < b; i++) {
        double r = at(s, i) - modes_at(q, k, s->t[i] - s->t[a], grad);
        sse += r * r;
        for (int p = 0; p < n; p++) {
            g[p] += grad[p] * r;
            for (int c = 0; c <= p; c++)
                A[p][c] += grad[p] * grad[c];
        }
    }
    return sse;
}

/* x solving M x = y by Gauss-Jordan (M n x n, row-major in m, overwritten); 0, or -1. */
static int solve_small(double *m, double *y, int n, double *x)
{
    for (int c = 0; c < n; c++) {
        if (!(fabs(m[c * n + c]) > 0))
            return -1;
        for (int r = 0; r < n; r++)
            if (r != c) {
                double f = m[r * n + c] / m[c * n + c];
                for (int j = c; j < n; j++)
                    m[r * n + j] -= f * m[c * n + j];
                y[r] -= f * y[c];
            }
    }
    for (int c = 0; c < n; c++)
        x[c] = y[c] / m[c * n + c];
    return 0;
}

/* 1 for the rates and angular frequencies, which the first step holds (at q's start the
 * amplitudes are 0 and they have no gradient). */
static int rate_or_frequency(int p)
{
    return p > 0 && (p - 1) % 4 >= 2;
}

/* Levenberg-Marquardt on the samples [a, b) from q (improved in place, the first step for
 * the amplitudes alone). Returns the residuals' variance, or NaN when the fit fails; var[i]
 * the variance of parameter i. */
static double modes_fit(const struct signal *s, long a, long b, int k, double *q, double *var)
{
    int n = 1 + 4 * k;
    double A[MODE_PARAMS][MODE_PARAMS], g[MODE_PARAMS], M[MODE_PARAMS * MODE_PARAMS];
    double y[MODE_PARAMS], step[MODE_PARAMS], trial[MODE_PARAMS], lambda = 1e-3;
    double sse = modes_normal(s, a, b, k, q, A, g);
    for (int it = 0; it < 100 && lambda < 1e8; it++) {
        for (int p = 0; p < n; p++) {
            for (int c = 0; c < n; c++) {
                double v = c <= p ? A[p][c] : A[c][p];
                int held = it == 0 && (rate_or_frequency(p) || rate_or_frequency(c));
                M[p * n + c] = held ? (p == c) : v * (p == c ? 1 + lambda : 1);
            }
            y[p] = it == 0 && rate_or_frequency(p) ? 0 : g[p];
        }
        if (solve_small(M, y, n, step) != 0)
            return NAN;
        for (int p = 0; p < n; p++)
            trial[p] = q[p] + step[p];
        double At[MODE_PARAMS][MODE_PARAMS], gt[MODE_PARAMS];
        double now = modes_normal(s, a, b, k, trial, At, gt);
        if (!(now < sse)) {
            lambda *= 10;
            continue;
        }
        int done = sse - now < 1e-10 * sse;
        memcpy(q, trial, sizeof(double) * (size_t)n), memcpy(A, At, sizeof A),
            memcpy(g, gt, sizeof g);
        sse = now, lambda *= 0.3;
        if (done && it > 0)
            break;
    }
    /* the parameters' variances: the diagonal of (J'J)^-1 times the residuals' variance */
    double v = sse / (double)(b - a > n ? b - a - n : 1);
    for (int p = 0; p < n; p++) {
        for (int r = 0; r < n; r++)
            for (int c = 0; c < n; c++)
                M[r * n + c] = c <= r ? A[r][c] : A[c][r];
        for (int r = 0; r < n; r++)
            y[r] = r == p;
        if (solve_small(M, y, n, step) != 0)
            return NAN;
        var[p] = v * step[p];
    }
    return v;
}

/* The strongest component and its close neighbour (Hz f, f2; 1/s the first's rate from its
 * envelope) fitted together over [a, b): d's frequency, rate and what follows from them
 * replaced by the fit's, and the neighbour's given, when the fit holds (both decaying, each
 * within 1 Hz of where the spectrum put it). */
static void fit_close_modes(const struct signal *s, long a, long b, double f, double f2,
                            struct felds_loadcell_damping *d)
{
    double q[MODE_PARAMS] = {0}, cov[MODE_PARAMS];
    q[0] = 0;
    double start[2] = {f, f2};
    for (int m = 0; m < 2; m++)
        q[1 + 4 * m + 2] = d->rate, q[1 + 4 * m + 3] = 2 * FELDS_PI * start[m];
    double var = modes_fit(s, a, b, 2, q, cov);
    if (isnan(var))
        return;
    for (int m = 0; m < 2; m++)
        if (!(q[1 + 4 * m + 2] > 0 && fabs(q[1 + 4 * m + 3] / (2 * FELDS_PI) - start[m]) < 1))
            return;
    /* the stronger of the two is the interval's strongest component */
    int big = hypot(q[1], q[2]) >= hypot(q[5], q[6]) ? 0 : 1, other = 1 - big;
    const double *p = q + 1 + 4 * big, *o = q + 1 + 4 * other;
    double rate = p[2], w = p[3];
    d->frequency = w / (2 * FELDS_PI), d->rate = rate, d->rate_error = sqrt(cov[1 + 4 * big + 2]);
    d->amplitude = hypot(p[0], p[1]) * exp(-rate * (d->from - s->t[a]));
    d->ratio = rate / sqrt(rate * rate + w * w);
    d->time_5pct = log(20) / rate, d->time_1pct = log(100) / rate;
    d->near_frequency = o[3] / (2 * FELDS_PI), d->near_rate = o[2];
}

/* The decay of [from, to): the envelope of the interval's strongest component (through a
 * band about it, half as wide as the way to the nearest other component, at most 30 % of its
 * frequency), from two periods in (where the transform's edge shows) until it first falls to
 * 5 noise or to 1 % of where it started, fitted with an exponential. */
static void fit_damping(const struct signal *s, double from, double to, double noise,
                        struct felds_loadcell_damping *d)
{
    memset(d, 0, sizeof *d);
    long a = index_at(s, from), b = index_at(s, to), n = b - a;
    if (isnan(from) || n < (long)(0.2 * s->rate) || n < 16)
        return;
    struct felds_spectrum sp;
    struct felds_spectrum_options so = {felds_window_hann, 0, 0, 4};
    if (felds_spectrum_compute(s->x + a * s->stride, n, s->stride, s->rate, &so, &sp, NULL) !=
        FELDS_OK)
        return;
    struct felds_peak p[FELDS_LOADCELL_MAX_PEAKS];
    int peaks = felds_spectrum_peaks(&sp, 1, 0.5 * s->rate, 6, p, FELDS_LOADCELL_MAX_PEAKS);
    felds_spectrum_free(&sp);
    if (peaks < 1)
        return;
    double f = p[0].frequency, half = 0.3 * f;
    for (int i = 1; i < peaks; i++)
        half = fmin(half, 0.5 * fabs(p[i].frequency - f));
    double *env = malloc(sizeof(double) * (size_t)n);
    if (!env || felds_envelope(s->x + a * s->stride, n, s->stride, s->rate, f - half, f + half,
                               env, NULL) != FELDS_OK) {
        free(env);
        return;
    }
    long start = (long)(2 * s->rate / f), end = start;
    double floor = start < n ? fmax(5 * noise, 0.01 * env[start]) : INFINITY;
    while (end < n && env[end] > floor)
        end++;
    struct felds_decay fit;
    if (end - start >= 8 &&
        felds_decay_fit(s->t + a + start, env + start, end - start, 0, &fit, NULL) == FELDS_OK &&
        fit.rate > 0) {
        double w = 2 * FELDS_PI * f;
        double t0 = s->t[a + start];
        *d = (struct felds_loadcell_damping){1, t0, s->t[a + end - 1], f,
                                             fit.amplitude * exp(-fit.rate * t0), fit.rate,
                                             fit.rate_error,
                                             fit.rate / sqrt(fit.rate * fit.rate + w * w),
                                             log(20) / fit.rate, log(100) / fit.rate, NAN, NAN};
        /* a component within 40 % of it leaks through the band: the two fitted together */
        for (int i = 1; i < peaks; i++)
            if (fabs(p[i].frequency - f) < 0.4 * f) {
                fit_close_modes(s, a + start, a + end, f, p[i].frequency, d);
                break;
            }
    }
    free(env);
}

/* Where the decays are fitted: after the release until the impact (at most 3 s), after
 * the impact until the deceleration (the same). */
static void damping_intervals(const struct signal *s, const struct felds_loadcell_analysis *r,
                              double release[2], double impact[2])
{
    double end = s->t[s->n - 1], stop = r->deceleration.found ? r->deceleration.t - 0.01 : end;
    release[0] = release[1] = impact[0] = impact[1] = NAN;
    if (r->release.found) {
        release[0] = r->release.t + 0.02;
        release[1] = fmin(r->impact.found ? r->impact.t - 0.005 : stop, release[0] + 3);
    }
    if (r->impact.found) {
        impact[0] = r->impact.t + 0.01;
        impact[1] = fmin(stop, impact[0] + 3);
    }
}

/* The peaks of s's spectrum over the options' window (or from the release to the impact),
 * the spectrum itself kept in *keep when given. Returns how many; *resolution in Hz. */
static int window_peaks(const struct signal *s, const struct felds_loadcell_options *opt,
                        const struct felds_loadcell_analysis *r, struct felds_peak *peaks,
                        double *resolution, struct felds_spectrum *keep)
{
    long a = index_at(s, r->spectrum.from), b = index_at(s, r->spectrum.to);
    struct felds_spectrum_options so = {opt->window_type ? opt->window_type
                                                         : felds_window_rectangular,
                                        (long)(opt->segment * s->rate), 0.5, opt->zero_pad};
    struct felds_spectrum sp;
    if (b - a < 8 || felds_spectrum_compute(s->x + a * s->stride, b - a, s->stride, s->rate, &so,
                                            &sp, NULL) != FELDS_OK)
        return 0;
    *resolution = sp.resolution;
    double f_max = isnan(opt->f_max) ? 0.5 * s->rate : opt->f_max;
    int n = felds_spectrum_peaks(&sp, opt->f_min, f_max, 6, peaks, FELDS_LOADCELL_MAX_PEAKS);
    if (keep)
        *keep = sp;
    else
        felds_spectrum_free(&sp);
    return n;
}

static void spectrum_of_window(const struct signal *s, const struct felds_loadcell_options *opt,
                               struct felds_loadcell_analysis *r)
{
    double from = opt->window[0], to = opt->window[1];
    if (isnan(from) || isnan(to)) {
        from = r->release.found ? r->release.t : s->t[0];
        to = r->impact.found ? r->impact.t : fmin(s->t[s->n - 1], from + 1.5);
    }
    r->spectrum.from = from, r->spectrum.to = to;
    r->spectrum.npeaks =
        window_peaks(s, opt, r, r->spectrum.peaks, &r->spectrum.resolution, &r->sum_spectrum);
}

/* The rocking over [iv[0], iv[1]) (struct felds_loadcell_rocking). */
static void find_rocking(const struct felds_loadcell_recording *rec, const struct signal *sum,
                         const double iv[2], struct felds_loadcell_rocking *out)
{
    memset(out, 0, sizeof *out);
    out->from = iv[0], out->to = iv[1];
    long a = index_at(sum, iv[0]), b = index_at(sum, iv[1]), n = b - a;
    int C = rec->channels;
    if (C < 2 || isnan(iv[0]) || n < 64)
        return;
    double *res = malloc(sizeof *res * (size_t)n * C), sum_mean = 0, ss = 0;
    if (!res)
        return;
    for (long i = a; i < b; i++)
        sum_mean += at(sum, i) / n;
    for (long i = a; i < b; i++)
        ss += (at(sum, i) - sum_mean) * (at(sum, i) - sum_mean);
    double noise2 = 0; /* the cells' mean noise variance */
    for (int k = 0; k < C; k++) {
        struct signal ch = {rec->t, rec->n, sum->rate, rec->v + k, C};
        double mean = 0, xs = 0, nk = noise_rms(&ch);
        noise2 += nk * nk / C;
        for (long i = a; i < b; i++)
            mean += at(&ch, i) / n;
        for (long i = a; i < b; i++)
            xs += (at(&ch, i) - mean) * (at(sum, i) - sum_mean);
        double beta = ss > 0 ? xs / ss : 1.0 / C; /* this cell's share of the heave */
        for (long i = a; i < b; i++)
            res[(size_t)k * n + (i - a)] = at(&ch, i) - mean - beta * (at(sum, i) - sum_mean);
    }
    /* the cells' spectra combined: the root of their summed squares */
    struct felds_spectrum_options so = {felds_window_hann, 0, 0, 4};
    struct felds_spectrum all = {0}, one;
    int ok = 1;
    for (int k = 0; k < C && ok; k++) {
        ok = felds_spectrum_compute(res + (size_t)k * n, n, 1, sum->rate, &so, &one, NULL) ==
             FELDS_OK;
        if (!ok)
            break;
        if (k == 0) {
            all = one;
            for (long j = 0; j < all.bins; j++)
                all.amplitude[j] *= all.amplitude[j];
            continue;
        }
        for (long j = 0; j < all.bins; j++)
            all.amplitude[j] += one.amplitude[j] * one.amplitude[j];
        felds_spectrum_free(&one);
    }
    struct felds_peak p;
    if (ok) {
        for (long j = 0; j < all.bins; j++)
            all.amplitude[j] = sqrt(all.amplitude[j]);
        /* a Hann window's noise amplitude is sigma sqrt(6 / n) a cell */
        double floor = 10 * sqrt(noise2 * C * 6.0 / n);
        if (felds_spectrum_peaks(&all, 2, 0.5 * sum->rate, 6, &p, 1) == 1 && p.amplitude > floor)
            out->found = 1, out->frequency = p.frequency;
    }
    felds_spectrum_free(&all);
    if (out->found) {
        int top = 0;
        for (int k = 0; k < C; k++) {
            felds_tone(res + (size_t)k * n, n, 1, sum->rate, out->frequency, felds_window_hann,
                       &out->amplitude[k], &out->phase[k]);
            top = out->amplitude[k] > out->amplitude[top] ? k : top;
        }
        double ref = out->phase[top];
        for (int k = 0; k < C; k++)
            out->phase[k] = remainder(out->phase[k] - ref, 2 * FELDS_PI);
    }
    free(res);
}

/* The two strongest components after the impact, and the secondary one's phase in each
 * channel against the first's. */
static void find_beats(const struct felds_loadcell_recording *rec, const struct signal *sum,
                       const double interval[2], struct felds_loadcell_analysis *r)
{
    long a = index_at(sum, interval[0]), b = index_at(sum, interval[1]);
    struct felds_spectrum sp;
    struct felds_spectrum_options so = {felds_window_hann, 0, 0, 4};
    if (isnan(interval[0]) || b - a < 16 ||
        felds_spectrum_compute(sum->x + a, b - a, 1, sum->rate, &so, &sp, NULL) != FELDS_OK)
        return;
    /* the strongest component, then the most prominent other one within an octave of it */
    struct felds_peak p[2], near[FELDS_LOADCELL_MAX_PEAKS];
    int n = felds_spectrum_peaks(&sp, 1, 0.5 * sum->rate, 6, p, 1);
    int m = n ? felds_spectrum_peaks(&sp, 0.5 * p[0].frequency, 2 * p[0].frequency, 6, near,
                                     FELDS_LOADCELL_MAX_PEAKS)
              : 0;
    if (n == 1 && r->rocking_impact.found && /* the cells' rocking, which the sum may cancel */
        fabs(r->rocking_impact.frequency - p[0].frequency) > 2 * sp.resolution)
        p[n++] = (struct felds_peak){r->rocking_impact.frequency, 0, 0};
    for (int i = 0; i < m && n < 2; i++)
        if (fabs(near[i].frequency - p[0].frequency) > 2 * sp.resolution)
            p[n++] = near[i];
    felds_spectrum_free(&sp);
    if (n < 2)
        return;
    r->beats.found = 1;
    r->beats.primary = p[0].frequency, r->beats.secondary = p[1].frequency;
    r->beats.period = 1 / fabs(p[0].frequency - p[1].frequency);
    int in = 1, out = 0;
    double phase0 = 0;
    for (int k = 0; k < rec->channels; k++) {
        double amp, ph;
        felds_tone(rec->v + (size_t)a * rec->channels + k, b - a, rec->channels, sum->rate,
                   p[1].frequency, felds_window_hann, &amp, &ph);
        if (k == 0)
            phase0 = ph;
        double rel = remainder(ph - phase0, 2 * FELDS_PI);
        r->channel[k].secondary_amplitude = amp;
        r->channel[k].secondary_phase = rel;
        in &= fabs(rel) < FELDS_PI / 4;
        out |= fabs(rel) > 3 * FELDS_PI / 4;
    }
    r->beats.in_phase = in ? 1 : out ? 0 : -1;
}

static void energy_of_preload(const struct felds_loadcell_options *opt,
                              struct felds_loadcell_analysis *r)
{
    if (!r->release.found || isnan(opt->cell_stiffness) || isnan(opt->probe_mass))
        return;
    double preload = 0;
    for (int k = 0; k < r->channels; k++)
        preload += fabs(r->channel[k].preload) / r->channels;
    r->energy.found = 1;
    r->energy.deflection = preload / opt->cell_stiffness;
    r->energy.energy = 0.5 * r->channels * opt->cell_stiffness * r->energy.deflection *
                       r->energy.deflection;
    r->energy.impact_speed = sqrt(2 * r->energy.energy / opt->probe_mass);
}

int felds_loadcell_analyse(const struct felds_loadcell_recording *rec,
                           const struct felds_loadcell_options *opt,
                           struct felds_loadcell_analysis *out, struct felds_error *err)
{
    struct felds_loadcell_options defaults;
    if (!opt) {
        felds_loadcell_options_default(&defaults);
        opt = &defaults;
    }
    memset(out, 0, sizeof *out);
    double rate = 0;
    int st = uniform_rate(rec, &rate, err);
    if (st != FELDS_OK)
        return st;
    double *total = malloc(sizeof(double) * (size_t)rec->n);
    if (!total)
        return felds_error_set(err, FELDS_ERR_NOMEM, "out of memory for the analysis");
    for (long i = 0; i < rec->n; i++) {
        total[i] = 0;
        for (int k = 0; k < rec->channels; k++)
            total[i] += rec->v[(size_t)i * rec->channels + k];
    }
    double w0 = opt->window[0], w1 = opt->window[1];
    if (!isnan(w0) && !isnan(w1) &&
        !(w1 > w0 && w0 < rec->t[rec->n - 1] && w1 > rec->t[0])) { /* an empty spectrum */
        free(total);
        felds_error_set(err, FELDS_ERR_RANGE,
                        "%g to %g s lies outside the recording (%g to %g s)", w0, w1, rec->t[0],
                        rec->t[rec->n - 1]);
        felds_error_locate(err, NULL, 0, "window");
        return FELDS_ERR_RANGE;
    }
    struct signal sum = {rec->t, rec->n, rate, total, 1};
    out->rate = rate;
    out->channels = rec->channels;
    out->noise = noise_rms(&sum);
    double preload = baseline(&sum);
    /* a recording without noise (a simulation's) still needs a bar for its events */
    double bar = fmax(out->noise, 1e-6 * fabs(preload));
    find_release(&sum, preload, bar, &out->release);
    long after = out->release.found ? index_at(&sum, out->release.t) : 0;
    find_deceleration(&sum, after, bar, &out->deceleration);
    long stop = out->deceleration.found ? index_at(&sum, out->deceleration.t - 0.01) : rec->n;
    if (out->release.found) {
        long from = index_at(&sum, out->release.t + 0.1);
        find_impact(&sum, from, stop, bar, &out->impact);
        if (!out->impact.found) /* a slow probe's: no jump, a bend away from the ringing */
            find_slow_impact(&sum, from, stop, &out->impact);
    }
    spectrum_of_window(&sum, opt, out);
    double release[2], impact[2];
    damping_intervals(&sum, out, release, impact);
    fit_damping(&sum, release[0], release[1], out->noise, &out->after_release);
    fit_damping(&sum, impact[0], impact[1], out->noise, &out->after_impact);
    for (int k = 0; k < rec->channels; k++) {
        struct signal ch = {rec->t, rec->n, rate, rec->v + k, rec->channels};
        double noise = noise_rms(&ch);
        out->channel[k].preload = out->release.found ? baseline(&ch) : 0;
        fit_damping(&ch, release[0], release[1], noise, &out->channel[k].after_release);
        fit_damping(&ch, impact[0], impact[1], noise, &out->channel[k].after_impact);
        double resolution;
        out->channel[k].npeaks =
            window_peaks(&ch, opt, out, out->channel[k].peaks, &resolution, NULL);
    }
    find_rocking(rec, &sum, release, &out->rocking_release);
    find_rocking(rec, &sum, impact, &out->rocking_impact);
    find_beats(rec, &sum, impact, out);
    energy_of_preload(opt, out);
    out->sum = total;
    return FELDS_OK;
}

void felds_loadcell_analysis_free(struct felds_loadcell_analysis *a)
{
    free(a->sum);
    a->sum = NULL;
    felds_spectrum_free(&a->sum_spectrum);
}
