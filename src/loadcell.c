/* felds — load-cell recordings in LabVIEW's measurement format and delimited text. */
#include "felds/loadcell.h"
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

/* Where a LabVIEW file's data begin (the line after its column names, in *names) and its
 * separators. 0 when the text is not a LabVIEW measurement file. */
static long lvm_layout(struct text *tx, char *sep, int *decimal_comma, long *names)
{
    if (tx->nlines < 1 || strncmp(tx->line[0], "LabVIEW Measurement", 19) != 0)
        return 0;
    int headers = 0;
    for (long i = 1; i < tx->nlines; i++) {
        const char *l = tx->line[i];
        if (strncmp(l, "Decimal_Separator", 17) == 0 && *decimal_comma < 0)
            *decimal_comma = strchr(l + 17, ',') != NULL;
        else if (strncmp(l, "Separator", 9) == 0)
            *sep = strstr(l, "Comma") ? ',' : strstr(l, "Semicolon") ? ';' : '\t';
        else if (strncmp(l, "***End_of_Header***", 19) == 0 && ++headers == 2) {
            *names = i + 1 < tx->nlines ? i + 1 : -1;
            return i + 2;
        }
    }
    return 0;
}

/* The first line of numbers of a delimited text, its separator and decimal comma. */
static long text_layout(struct text *tx, char *sep, int *decimal_comma, long *names)
{
    for (long i = 0; i < tx->nlines; i++) {
        if (blank(tx->line[i]) || tx->line[i][0] == '#')
            continue;
        char copy[4096], *field[FELDS_LOADCELL_MAX_CHANNELS + 2];
        snprintf(copy, sizeof copy, "%s", tx->line[i]);
        char s = detect_separator(copy);
        int dc = *decimal_comma >= 0 ? *decimal_comma : s != ',' && strchr(copy, ',') != NULL;
        int n = split(copy, s, field, FELDS_LOADCELL_MAX_CHANNELS + 1), all = n > 0;
        for (int k = 0; k < n && all && n <= FELDS_LOADCELL_MAX_CHANNELS + 1; k++) {
            double x;
            all = number(field[k], dc, &x);
        }
        if (all) {
            *sep = s, *decimal_comma = dc;
            *names = i > 0 && !blank(tx->line[i - 1]) ? i - 1 : -1;
            return i;
        }
    }
    return -1;
}

static int read_rows(struct text *tx, const char *path, long first, char sep, int decimal_comma,
                     const struct felds_loadcell_read_options *opt,
                     struct felds_loadcell_recording *rec, struct felds_error *err)
{
    int has_time = !(opt->rate > 0), ncols = -1;
    long cap = 0;
    for (long i = first; i < tx->nlines; i++) {
        if (blank(tx->line[i]))
            continue;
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
        double t = has_time ? row[0] : rec->n / opt->rate;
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
    long names = -1, first = st == FELDS_OK ? lvm_layout(&tx, &sep, &decimal_comma, &names) : 0;
    if (st == FELDS_OK && first == 0)
        first = text_layout(&tx, &sep, &decimal_comma, &names);
    if (st == FELDS_OK && first < 0)
        st = felds_fail_file(err, path, FELDS_ERR_INVALID, "no rows of numbers");
    if (decimal_comma < 0)
        decimal_comma = 0;
    /* The names' line is split after the rows: both split in place, and rows come first. */
    char names_copy[4096] = "";
    if (st == FELDS_OK && names >= 0)
        snprintf(names_copy, sizeof names_copy, "%s", tx.line[names]);
    if (st == FELDS_OK)
        st = read_rows(&tx, path, first, sep, decimal_comma, opt, rec, err);
    if (st == FELDS_OK)
        read_names(names >= 0 ? names_copy : NULL, sep, !(opt->rate > 0), rec);
    text_free(&tx);
    if (st != FELDS_OK)
        felds_loadcell_recording_free(rec);
    return st;
}
