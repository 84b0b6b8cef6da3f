/* felds CLI — what every sub-command shares: common options, experiment loading, error
 * messages and exit codes (0 success, 1 runtime failure, 2 bad input or usage). */
#ifndef FELDS_CLI_H
#define FELDS_CLI_H

#include <getopt.h>
#include <stdio.h>

#include "felds/felds.h"

#define CLI_MAX_SETS 64

struct cli_common {
    int json, quiet;
    const char *out_dir; /* --out DIR */
    const char *sets[CLI_MAX_SETS];
    int nsets;
};

/* Long options every computing command takes; append to a command's option table. */
enum {
    OPT_JSON = 1000,
    OPT_QUIET,
    OPT_OUT,
    OPT_SET,
    OPT_HELP,
    OPT_CACHE,
    OPT_EXACT,
    OPT_FIRST_COMMAND_OPTION
};
#define CLI_COMMON_OPTIONS                                                                         \
    {"json", no_argument, NULL, OPT_JSON}, {"quiet", no_argument, NULL, OPT_QUIET},                \
        {"out", required_argument, NULL, OPT_OUT}, {"set", required_argument, NULL, OPT_SET},      \
        {"cache", required_argument, NULL, OPT_CACHE},                                             \
    {                                                                                              \
        "help", no_argument, NULL, OPT_HELP                                                        \
    }

/* The flight commands' --exact: --set magnet.flight_force=exact, where it stands. */
#define CLI_EXACT_OPTION {"exact", no_argument, NULL, OPT_EXACT}

struct cli_command {
    const char *name;
    int (*run)(int argc, char **argv); /* argv[0] is the command's name */
    const char *summary;
    const char *help;
};

/* Steps getopt_long through a command's options (call cli_options_begin first): the common
 * options and bad ones are handled here. Returns CLI_OPTION with *c set to a command option
 * for the caller, CLI_DONE after the last one, or an exit code (>= 0) to return at once
 * (after --help, or a usage error that was reported). */
enum { CLI_DONE = -1, CLI_OPTION = -2 };
void cli_options_begin(void);
int cli_next_option(int argc, char **argv, const struct option *options,
                    const struct cli_command *cmd, struct cli_common *co, int *c);

/* Takes the optional experiment FILE left after the options into *file (NULL when none:
 * the built-in experiment); reports any further argument and returns 2, else 0. */
int cli_experiment_argument(const struct cli_command *cmd, int argc, char **argv,
                            const char **file);

/* Checks a --format value: png, svg or pdf; reports and returns 2 otherwise, else 0. */
int cli_check_format(const struct cli_command *cmd, const char *format);

/* Prints "felds: error: ..." and returns 2. */
int cli_usage(const struct cli_command *cmd, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Prints err as "felds: error: FILE:LINE: key: message" and returns the exit code for its
 * status (2 for input errors, 1 otherwise). */
int cli_report(const struct felds_error *err);

/* Loads the experiment: the file at path (or the built-in default when path is NULL), then
 * the drop called drop (unless NULL), then the --set overrides, then finishes it. Returns an
 * exit code (0 on success), reporting any error. */
int cli_load_experiment(const char *path, const char *drop, const struct cli_common *co,
                        struct felds_config *cfg);

/* Checks an option's value where it enters, by the one table of what each option of each
 * command takes (cli/values.c: quantities with their units and signs, counts, lists, ranges):
 * an empty value, trailing text, NaN, an infinity or a value out of range is reported naming
 * the option, and returns 2; 0 when the value passes or the option takes none of the table's.
 * cli_next_option calls it for every option of every command. */
int cli_check_value(const char *command, const char *option, const char *text);

/* Prints that table, a line an option (felds help options). */
void cli_print_value_rules(FILE *out);

/* Parses the quantity text of option name in the SI unit `unit`; reports and returns 2 on
 * error, 0 on success. */
int cli_quantity(const char *name, const char *text, const char *unit, double *v);

/* Parses --window T0:T1 (times with units, T1 after T0) into w; reports a bad one as cmd's
 * usage error and returns 2, else 0. */
int cli_window(const struct cli_command *cmd, const char *text, double w[2]);

/* Parses a positive whole number; reports and returns 2 on error. */
int cli_count(const char *name, const char *text, int *v);

/* Parses --rtol, the integrator's relative tolerance, in (0, 1); reports and returns 2 on
 * error. */
int cli_tolerance(const char *text, double *rtol);

/* Parses --mesh for the FEM: fine (0.5 mm), normal (1 mm), coarse (2 mm) or an element size;
 * reports and returns 2 on error. */
int cli_mesh_size(const char *text, double *size);

/* Adds the fit's values named in text ("scale,friction,...", felds/fit.h) to *free_mask;
 * reports an unknown name as cmd's usage error and returns 2, else 0. */
int cli_fit_free(const struct cli_command *cmd, const char *text, unsigned *free_mask);

/* Creates the output directory and holds it for the run; reports and returns an exit code. */
int cli_make_out_dir(const char *dir);

/* Holds the output directory for the run when it exists already, without making it (a
 * command refused later leaves no folder behind); reports and returns an exit code. */
int cli_hold_out_dir(const char *dir);

void cli_print_help(const struct cli_command *cmd);

/* The processes under mpirun (and only there, so that the ordinary binary starts without
 * libmpi): the MPI module joins them in cli_processes_begin (0, or an exit code when it
 * cannot be loaded); alone, rank 0 of 1 without callbacks. cli_processes_end leaves MPI and
 * returns code. */
struct cli_processes {
    struct felds_study_processes p;
    void (*end)(void); /* the MPI module's, once begun */
};
int cli_processes_begin(struct cli_processes *p);
int cli_processes_end(struct cli_processes *p, int code);

/* A sub-command of a family ("felds coil design"). */
struct cli_subcommand {
    const char *name;
    int (*run)(int argc, char **argv); /* argv[0] is the sub-command's name */
};

/* Runs the sub-command named by argv[1] (help without one: exit 2; with --help: exit 0). */
int cli_dispatch(const struct cli_command *family, const struct cli_subcommand *subs, int n,
                 int argc, char **argv);

struct felds_fem_solution;
/* The FEM's figures of the magnet alone in dir: fem_map.FORMAT (|B| and flux lines) and
 * fem_axis.FORMAT (B and mu0 H along the axis), with fem_map.csv and fem_axis.csv. */
int cli_fem_figures(const struct felds_fem_solution *s, const char *dir, const char *format,
                    struct felds_error *err);

extern const struct cli_command cli_config_command, cli_coil_command, cli_demo_command,
    cli_field_command, cli_force_command, cli_table_command, cli_bench_command, cli_reach_command,
    cli_gun_command, cli_impact_command, cli_sec_command, cli_fly_command, cli_sweep_command,
    cli_montecarlo_command, cli_fem_command, cli_campaign_command, cli_synth_command, cli_loadcell_command,
    cli_track_command, cli_fit_command, cli_report_command, cli_design_command;

#endif
