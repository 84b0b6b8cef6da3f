/* felds — atomic output files and CSV tables. */
#define _POSIX_C_SOURCE 200809L
#include "felds/output.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <threads.h>
#include <unistd.h>

static int io_error(struct felds_error *err, const char *path, const char *what)
{
    felds_error_set(err, FELDS_ERR_IO, "cannot %s: %s", what, strerror(errno));
    felds_error_locate(err, path, 0, NULL);
    return FELDS_ERR_IO;
}

/* The temporary files now open, for felds_output_remove_temporaries: slots written under
 * the lock and read by a signal handler without it (a pointer store is whole; a slot is set
 * once its path is complete and cleared before the file is renamed or removed). */
enum { TEMPORARIES = 64 };
static const char *volatile temporaries[TEMPORARIES];
static once_flag registry_once = ONCE_FLAG_INIT;
static mtx_t registry_lock;

static void registry_init(void)
{
    mtx_init(&registry_lock, mtx_plain);
}

static void register_temporary(const char *temp, int add)
{
    call_once(&registry_once, registry_init);
    mtx_lock(&registry_lock);
    for (int i = 0; i < TEMPORARIES; i++)
        if (add ? temporaries[i] == NULL : temporaries[i] == temp) {
            temporaries[i] = add ? temp : NULL;
            break;
        }
    mtx_unlock(&registry_lock);
}

void felds_output_remove_temporaries(void)
{
    for (int i = 0; i < TEMPORARIES; i++) {
        const char *t = temporaries[i];
        if (t)
            unlink(t);
    }
}

static int invalid(struct felds_error *err, const char *path, const char *msg)
{
    felds_error_set(err, FELDS_ERR_INVALID, "%s", msg);
    felds_error_locate(err, path, 0, NULL);
    return FELDS_ERR_INVALID;
}

/* The file that writing to path means: path itself, or the end of its chain of symbolic
 * links (made relative to each link's folder), which need not exist yet. */
static int resolve_links(const char *path, char *out, size_t n)
{
    if (snprintf(out, n, "%s", path) >= (int)n)
        return -1;
    for (int hops = 0; hops < 40; hops++) {
        struct stat sb;
        if (lstat(out, &sb) != 0 || !S_ISLNK(sb.st_mode))
            return 0;
        char target[FELDS_PATH_MAX];
        ssize_t len = readlink(out, target, sizeof target - 1);
        if (len < 0)
            return -1;
        target[len] = '\0';
        if (target[0] == '/') {
            if (snprintf(out, n, "%s", target) >= (int)n)
                return -1;
        } else {
            char *slash = strrchr(out, '/');
            size_t dir = slash ? (size_t)(slash - out) + 1 : 0;
            if (dir + strlen(target) >= n)
                return -1;
            memmove(out + dir, target, strlen(target) + 1);
        }
    }
    return -1; /* a loop */
}

int felds_outfile_open(struct felds_outfile *of, const char *path, struct felds_error *err)
{
    of->fp = NULL;
    of->temp[0] = '\0';
    of->special = 0;
    if (resolve_links(path, of->path, sizeof of->path) != 0)
        return invalid(err, path, "the path is too long, or its symbolic links go round");
    struct stat sb;
    if (stat(of->path, &sb) == 0 && S_ISDIR(sb.st_mode))
        return invalid(err, path, "is a directory");
    of->special = stat(of->path, &sb) == 0 && !S_ISREG(sb.st_mode);
    const char *tmpdir = getenv("TMPDIR");
    int n = of->special ? snprintf(of->temp, sizeof of->temp, "%s/felds.tmp.XXXXXX",
                                   tmpdir && tmpdir[0] ? tmpdir : "/tmp")
                        : snprintf(of->temp, sizeof of->temp, "%s.tmp.XXXXXX", of->path);
    if (n >= (int)sizeof of->temp) {
        of->temp[0] = '\0';
        return invalid(err, path, "path is too long");
    }
    int fd = mkstemp(of->temp);
    if (fd < 0) {
        of->temp[0] = '\0';
        return io_error(err, path, "create");
    }
    register_temporary(of->temp, 1);
    fchmod(fd, 0644);
    of->fp = fdopen(fd, "w");
    if (!of->fp) {
        close(fd);
        register_temporary(of->temp, 0);
        unlink(of->temp);
        of->temp[0] = '\0';
        return io_error(err, path, "open");
    }
    return FELDS_OK;
}

/* The temporary file's bytes into the special destination, which is opened, not replaced. */
static int copy_to_special(const char *from, const char *to)
{
    FILE *in = fopen(from, "rb"), *out = in ? fopen(to, "wb") : NULL;
    int failed = !in || !out;
    char buf[65536];
    size_t got;
    while (!failed && (got = fread(buf, 1, sizeof buf, in)) > 0)
        failed = fwrite(buf, 1, got, out) != got;
    failed |= in && ferror(in);
    if (in)
        fclose(in);
    if (out)
        failed |= fclose(out) != 0;
    return failed ? -1 : 0;
}

int felds_outfile_commit(struct felds_outfile *of, struct felds_error *err)
{
    int failed = 0;
    if (of->fp) {
        failed = fflush(of->fp) != 0 || ferror(of->fp) ||
                 (!of->special && fsync(fileno(of->fp)) != 0);
        failed |= fclose(of->fp) != 0;
        of->fp = NULL;
    }
    register_temporary(of->temp, 0);
    if (!failed && (of->special ? copy_to_special(of->temp, of->path) == 0
                                : rename(of->temp, of->path) == 0)) {
        if (of->special)
            unlink(of->temp);
        of->temp[0] = '\0';
        return FELDS_OK;
    }
    int st = io_error(err, of->path, "write");
    unlink(of->temp);
    of->temp[0] = '\0';
    return st;
}

void felds_outfile_abort(struct felds_outfile *of)
{
    if (of->fp)
        fclose(of->fp);
    of->fp = NULL;
    if (of->temp[0])
        register_temporary(of->temp, 0), unlink(of->temp);
    of->temp[0] = '\0';
}

static int make_one(const char *path)
{
    struct stat sb;
    return mkdir(path, 0755) == 0 || (errno == EEXIST && stat(path, &sb) == 0 &&
                                      S_ISDIR(sb.st_mode));
}

int felds_output_mkdir(const char *path, struct felds_error *err)
{
    char buf[FELDS_PATH_MAX];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
        return felds_error_set(err, FELDS_ERR_INVALID, "%s: path is too long", path);
    /* the parents first, as mkdir -p: a new user's --out runs/drop1 should just work */
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            make_one(buf); /* a parent that cannot be made fails the last mkdir, named */
            *p = '/';
        }
    if (make_one(buf))
        return FELDS_OK;
    return io_error(err, path, "create directory");
}

int felds_output_join(char *buf, size_t n, const char *dir, const char *name,
                      struct felds_error *err)
{
    size_t dl = strlen(dir);
    const char *sep = (dl > 0 && dir[dl - 1] != '/') ? "/" : "";
    if (snprintf(buf, n, "%s%s%s", dir, sep, name) >= (int)n) {
        felds_error_set(err, FELDS_ERR_INVALID, "path is too long");
        felds_error_locate(err, dir, 0, NULL);
        return FELDS_ERR_INVALID;
    }
    return FELDS_OK;
}

int felds_csv_open(struct felds_csv *csv, const char *path, const char *const *columns, int ncols,
                   struct felds_error *err)
{
    if (ncols < 1)
        return felds_error_set(err, FELDS_ERR_INVALID, "a CSV table needs a column");
    int st = felds_outfile_open(&csv->file, path, err);
    if (st != FELDS_OK)
        return st;
    csv->ncols = ncols;
    for (int i = 0; i < ncols; i++)
        fprintf(csv->file.fp, "%s%s", i ? "," : "", columns[i]);
    fputc('\n', csv->file.fp);
    return FELDS_OK;
}

int felds_csv_row(struct felds_csv *csv, const double *values)
{
    for (int i = 0; i < csv->ncols; i++) {
        if (i)
            fputc(',', csv->file.fp);
        if (!isnan(values[i]))
            fprintf(csv->file.fp, "%.12g", values[i]);
    }
    return fputc('\n', csv->file.fp) == EOF ? FELDS_ERR_IO : FELDS_OK;
}

int felds_csv_commit(struct felds_csv *csv, struct felds_error *err)
{
    return felds_outfile_commit(&csv->file, err);
}

void felds_csv_abort(struct felds_csv *csv)
{
    felds_outfile_abort(&csv->file);
}

int felds_csv_write(const char *path, const char *const *columns, int ncols, int nrows,
                    const double *data, struct felds_error *err)
{
    struct felds_csv csv;
    int st = felds_csv_open(&csv, path, columns, ncols, err);
    if (st != FELDS_OK)
        return st;
    for (int r = 0; r < nrows && st == FELDS_OK; r++)
        st = felds_csv_row(&csv, data + (size_t)r * (size_t)ncols);
    if (st != FELDS_OK) {
        felds_csv_abort(&csv);
        felds_error_set(err, FELDS_ERR_IO, "cannot write a row");
        felds_error_locate(err, path, 0, NULL);
        return FELDS_ERR_IO;
    }
    return felds_csv_commit(&csv, err);
}
