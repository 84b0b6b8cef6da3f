/* felds CLI — shared option handling, experiment loading and error reporting. */
#define _DEFAULT_SOURCE /* flock */
#include "cli.h"
#include "felds/cache.h"
#include "felds/module.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

void cli_print_help(const struct cli_command *cmd)
{
    fputs(cmd->help, stdout);
}

int cli_usage(const struct cli_command *cmd, const char *fmt, ...)
{
    va_list ap;
    fputs("felds: error: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    if (cmd)
        fprintf(stderr, "felds: see 'felds help %s'\n", cmd->name);
    return 2;
}

static int common_option(struct cli_common *co, int c, const char *arg,
                         const struct cli_command *cmd, int *exit_code)
{
    *exit_code = -1;
    switch (c) {
    case OPT_JSON:
        co->json = 1;
        return 1;
    case OPT_QUIET:
        co->quiet = 1;
        return 1;
    case OPT_OUT:
        co->out_dir = arg;
        return 1;
    case OPT_SET:
    case OPT_EXACT:
        if (co->nsets >= CLI_MAX_SETS)
            *exit_code = cli_usage(cmd, "at most %d --set options", CLI_MAX_SETS);
        else
            co->sets[co->nsets++] = c == OPT_EXACT ? "magnet.flight_force=exact" : arg;
        return 1;
    case OPT_CACHE: /* the cache's folder for this run, or none */
        if (felds_cache_set_dir(strcmp(arg, "off") == 0 ? "" : arg, NULL) != FELDS_OK)
            *exit_code = cli_usage(cmd, "--cache: the folder's name is too long");
        return 1;
    }
    return 0;
}

static int bad_option(const struct cli_command *cmd, int argc, char **argv)
{
    const char *bad = argv[optind - 1];
    /* inside a cluster of short options ("-0.06,0.01,0.01") getopt has not moved on yet: the
     * argument at fault is the one it is reading, not the one before */
    if (optopt && optopt < 256 && optind < argc && argv[optind][0] == '-' &&
        strchr(argv[optind] + 1, optopt))
        bad = argv[optind];
    if (bad[0] == '-' && (isdigit((unsigned char)bad[1]) || bad[1] == '.'))
        return cli_usage(cmd,
                         "'%s' is not an option; a value that starts with '-' goes with its "
                         "option, as --at=%s",
                         bad, bad);
    if (optopt && optopt < 256 && !strchr(bad, '='))
        return cli_usage(cmd, "option '%s' %s", bad,
                         strncmp(bad, "--", 2) == 0 || strlen(bad) == 2
                             ? "is unknown or needs a value"
                             : "is unknown");
    return cli_usage(cmd, "option '%s' is unknown or needs a value", bad);
}

int cli_report(const struct felds_error *err)
{
    char buf[1024];
    fprintf(stderr, "felds: error: %s\n", felds_error_format(err, buf, sizeof buf));
    return felds_status_is_input_error(err->status) ? 2 : 1;
}

int cli_load_experiment(const char *path, const char *drop, const struct cli_common *co,
                        struct felds_config *cfg)
{
    struct felds_error err;
    felds_error_clear(&err);
    int st = path ? felds_config_load_file(cfg, path, &err) : felds_config_default(cfg, &err);
    if (st == FELDS_OK)
        st = felds_config_apply_drop_sets(cfg, drop, co->sets, co->nsets, &err);
    if (st == FELDS_OK)
        st = felds_config_finish(cfg, &err);
    if (st != FELDS_OK)
        return cli_report(&err);
    for (int i = 0; i < cfg->n_warnings; i++)
        fprintf(stderr, "felds: warning: %s\n", cfg->warnings[i]);
    return 0;
}

int cli_quantity(const char *name, const char *text, const char *unit, double *v)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_quantity_parse(text, unit, v, &err) == FELDS_OK)
        return 0;
    fprintf(stderr, "felds: error: --%s: %s\n", name, err.message);
    return 2;
}

int cli_window(const struct cli_command *cmd, const char *text, double w[2])
{
    char a[64];
    const char *colon = strchr(text, ':');
    if (!colon || (size_t)(colon - text) >= sizeof a)
        return cli_usage(cmd, "--window: T0:T1 (got '%s')", text);
    memcpy(a, text, (size_t)(colon - text));
    a[colon - text] = '\0';
    if (cli_quantity("window", a, "s", &w[0]) || cli_quantity("window", colon + 1, "s", &w[1]))
        return 2;
    if (!(w[1] > w[0]))
        return cli_usage(cmd, "--window: T1 must be after T0");
    return 0;
}

int cli_count(const char *name, const char *text, int *v)
{
    char *end;
    long n = strtol(text, &end, 10);
    if (end == text || *end || n < 1 || n > INT_MAX) {
        fprintf(stderr, "felds: error: --%s: expected a whole number >= 1, got '%s'\n", name, text);
        return 2;
    }
    *v = (int)n;
    return 0;
}

int cli_tolerance(const char *text, double *rtol)
{
    char *end;
    double r = strtod(text, &end);
    if (end == text || *end || !(r > 0 && r < 1)) {
        fprintf(stderr, "felds: error: --rtol: expected a number in (0, 1), got '%s'\n", text);
        return 2;
    }
    *rtol = r;
    return 0;
}

int cli_mesh_size(const char *text, double *size)
{
    static const char *const names[] = {"fine", "normal", "coarse"};
    static const double sizes[] = {5e-4, 1e-3, 2e-3};
    for (int i = 0; i < 3; i++)
        if (!strcmp(text, names[i])) {
            *size = sizes[i];
            return 0;
        }
    if (cli_quantity("mesh", text, "m", size))
        return 2;
    if (!(*size >= 1e-4 && *size <= 0.01)) {
        fprintf(stderr, "felds: error: --mesh: an element size between 0.1 mm and 10 mm, or "
                        "fine, normal, coarse\n");
        return 2;
    }
    return 0;
}

/* The run takes the folder whole: a second felds writing into it at the same time would
 * interleave their files (the lock goes with the process). */
static int hold_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY);
    if (fd >= 0 && flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK) {
        close(fd);
        fprintf(stderr, "felds: error: %s: in use by another felds run\n", dir);
        return 2;
    }
    return 0; /* a folder that cannot be locked (a file system without locks) is still used */
}

int cli_make_out_dir(const char *dir)
{
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_output_mkdir(dir, &err) != FELDS_OK)
        return cli_report(&err);
    return hold_dir(dir);
}

int cli_hold_out_dir(const char *dir)
{
    struct stat sb;
    return stat(dir, &sb) == 0 && S_ISDIR(sb.st_mode) ? hold_dir(dir) : 0;
}

/* 1 when --help stands among the arguments (before a "--"), wherever and with whatever else. */
static int help_wanted(int argc, char **argv)
{
    for (int i = 1; i < argc && strcmp(argv[i], "--") != 0; i++)
        if (strcmp(argv[i], "--help") == 0)
            return 1;
    return 0;
}

/* Help: printed, and the process ends with 0 before anything is loaded, checked or written. */
static void help_and_exit(const struct cli_command *cmd)
{
    cli_print_help(cmd);
    fflush(stdout);
    exit(0);
}

int cli_dispatch(const struct cli_command *family, const struct cli_subcommand *subs, int n,
                 int argc, char **argv)
{
    if (argc < 2) {
        cli_print_help(family);
        return 2;
    }
    for (int i = 0; i < n; i++)
        if (strcmp(argv[1], subs[i].name) == 0)
            return subs[i].run(argc - 1, argv + 1);
    if (help_wanted(argc, argv))
        help_and_exit(family);
    return cli_usage(family, "unknown %s command '%s'", family->name, argv[1]);
}

void cli_options_begin(void)
{
    optind = 1;
    opterr = 0;
}

/* The argument that names the same existing file as out, other than out itself, or NULL. */
static const char *input_at(int argc, char **argv, const char *out)
{
    struct stat o, a;
    if (stat(out, &o) != 0 || !S_ISREG(o.st_mode))
        return NULL;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i], *eq = arg[0] == '-' ? strchr(arg, '=') : NULL;
        if (eq)
            arg = eq + 1;
        if (arg != out && stat(arg, &a) == 0 && a.st_dev == o.st_dev && a.st_ino == o.st_ino)
            return arg;
    }
    return NULL;
}

int cli_next_option(int argc, char **argv, const struct option *options,
                    const struct cli_command *cmd, struct cli_common *co, int *c)
{
    int code;
    if (optind == 1 && help_wanted(argc, argv))
        help_and_exit(cmd);
    for (;;) {
        int index = -1;
        *c = getopt_long(argc, argv, "", options, &index);
        if (*c == -1)
            return CLI_DONE;
        if (*c == '?')
            return bad_option(cmd, argc, argv);
        if (index >= 0 && optarg && cli_check_value(cmd->name, options[index].name, optarg))
            return 2;
        const char *input = *c == OPT_OUT ? input_at(argc, argv, optarg) : NULL;
        if (input)
            return cli_usage(cmd, "--out %s: is the input %s too: felds does not write over what "
                                  "it reads", optarg, input);
        if (!common_option(co, *c, optarg, cmd, &code))
            return CLI_OPTION;
        if (code >= 0)
            return code;
    }
}

/* 1 when argv[i], which stands where a file would, is a unit that lost its number: "--r-inner
 * 25 mm" read as --r-inner 25 and a file called mm. */
static int stray_unit(int argc, char **argv, int i)
{
    struct felds_unit u;
    return i >= 2 && i < argc && argv[i - 2][0] == '-' && argv[i][0] && access(argv[i], F_OK) != 0 &&
           felds_unit_parse(argv[i], &u, NULL) == FELDS_OK;
}

int cli_experiment_argument(const struct cli_command *cmd, int argc, char **argv,
                            const char **file)
{
    if (stray_unit(argc, argv, optind))
        return cli_usage(cmd,
                         "'%s' looks like a unit: give a value and its unit as one argument, "
                         "%s %s%s or %s '%s %s'",
                         argv[optind], argv[optind - 2], argv[optind - 1], argv[optind],
                         argv[optind - 2], argv[optind - 1], argv[optind]);
    *file = optind < argc ? argv[optind++] : NULL;
    if (optind < argc)
        return cli_usage(cmd, "unexpected argument '%s'", argv[optind]);
    return 0;
}

int cli_check_format(const struct cli_command *cmd, const char *format)
{
    if (strcmp(format, "png") && strcmp(format, "svg") && strcmp(format, "pdf"))
        return cli_usage(cmd, "--format must be png, svg or pdf, not '%s'", format);
    return 0;
}

int cli_processes_begin(struct cli_processes *p)
{
    memset(p, 0, sizeof *p);
    p->p.size = 1;
    const char *n = getenv("OMPI_COMM_WORLD_SIZE");
    if (!n)
        n = getenv("PMI_SIZE");
    if (!n || atoi(n) <= 1)
        return 0;
#ifdef FELDS_HAVE_MPI
    struct felds_error err;
    felds_error_clear(&err);
    void (*begin)(struct felds_study_processes *) = (void (*)(struct felds_study_processes *))
        felds_module_function("mpi", "felds_mpi_module_begin", &err);
    p->end = (void (*)(void))felds_module_function("mpi", "felds_mpi_module_end", &err);
    if (!begin || !p->end)
        return cli_report(&err);
    begin(&p->p);
    return 0;
#else
    fprintf(stderr, "felds: this felds was built without MPI: run it without mpirun\n");
    return 2;
#endif
}

int cli_processes_end(struct cli_processes *p, int code)
{
    if (p->end)
        p->end();
    return code;
}
