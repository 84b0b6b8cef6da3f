/* felds — the command-line tool: a thin layer of sub-commands over libfelds. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "felds/output.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#define HAVE_OPENMP "yes"
#else
#define HAVE_OPENMP "no"
#endif
#ifdef FELDS_HAVE_MPI
#define HAVE_MPI "yes"
#else
#define HAVE_MPI "no"
#endif

static const struct cli_command *const commands[] = {
    &cli_demo_command,  &cli_config_command,     &cli_coil_command, &cli_field_command,
    &cli_force_command, &cli_reach_command,      &cli_fly_command,  &cli_campaign_command,
    &cli_sweep_command, &cli_montecarlo_command, &cli_gun_command,  &cli_impact_command,
    &cli_sec_command,   &cli_synth_command,      &cli_loadcell_command, &cli_track_command, &cli_fit_command, &cli_report_command,
    &cli_design_command,
    &cli_table_command,
    &cli_fem_command,   &cli_bench_command,
};
#define NCOMMANDS (int)(sizeof commands / sizeof commands[0])

static void print_usage(FILE *out)
{
    fputs("usage: felds <command> [options]\n"
          "       felds help <command> | felds <command> --help | felds --version\n"
          "       felds help options   (what each option's value takes: kind, unit, sign)\n\n"
          "felds designs, simulates and analyses electromagnetic soft-docking experiments\n"
          "(the FELDs drop-tower experiment is built in as the default).\n\ncommands:\n",
          out);
    for (int i = 0; i < NCOMMANDS; i++)
        fprintf(out, "  %-10s %s\n", commands[i]->name, commands[i]->summary);
    fputs("\nEvery command takes --cache DIR: the folder of the cache of costly results (default\n"
          "$XDG_CACHE_HOME/felds, else ~/.cache/felds), or --cache off for none.\n"
          "Exit status: 0 success, 1 runtime failure, 2 bad input or usage.\n"
          "Documentation: docs/ (cli.md lists every command and option).\n",
          out);
}

/* The cache of costly results (docs/cli.md): $XDG_CACHE_HOME/felds, else ~/.cache/felds;
 * none when neither is set. */
static void set_cache_dir(void)
{
    const char *xdg = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
    char dir[FELDS_PATH_MAX] = "";
    if (xdg && xdg[0] == '/')
        snprintf(dir, sizeof dir, "%s/felds", xdg);
    else if (home && home[0] == '/')
        snprintf(dir, sizeof dir, "%s/.cache/felds", home);
    felds_cache_set_dir(dir, NULL); /* too long a name: no cache */
}

/* Ctrl-C, a hang-up or a kill request: the outputs being written are removed (no *.tmp.*
 * is left behind), then the signal ends the process as it would have. */
static void on_fatal_signal(int sig)
{
    felds_output_remove_temporaries();
    signal(sig, SIG_DFL);
    raise(sig);
}

static void clean_up_on_signals(void)
{
    const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    struct sigaction sa = {0};
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++)
        sigaction(sigs[i], &sa, NULL);
}

static const struct cli_command *find_command(const char *name)
{
    for (int i = 0; i < NCOMMANDS; i++)
        if (strcmp(commands[i]->name, name) == 0)
            return commands[i];
    return NULL;
}

static int help(int argc, char **argv)
{
    if (argc < 3) {
        print_usage(stdout);
        return 0;
    }
    if (strcmp(argv[2], "options") == 0) {
        cli_print_value_rules(stdout);
        return 0;
    }
    const struct cli_command *cmd = find_command(argv[2]);
    if (!cmd)
        return cli_usage(NULL, "unknown command '%s' (see 'felds --help')", argv[2]);
    cli_print_help(cmd);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_usage(stderr);
        return 2;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0) {
        print_usage(stdout);
        return 0;
    }
    if (strcmp(name, "--version") == 0) {
        printf("felds %s\n", felds_version());
        printf("parallel: OpenMP %s, MPI %s\n", HAVE_OPENMP, HAVE_MPI);
        printf("parts: FEM %s, figures %s, media %s\n", felds_built_with("fem") ? "yes" : "no",
               felds_built_with("plot") ? "yes" : "no", felds_built_with("media") ? "yes" : "no");
        return 0;
    }
    if (strcmp(name, "help") == 0)
        return help(argc, argv);
    const struct cli_command *cmd = find_command(name);
    if (!cmd)
        return cli_usage(NULL, "unknown command '%s' (see 'felds --help')", name);
    set_cache_dir();
    clean_up_on_signals();
    return cmd->run(argc - 1, argv + 1);
}
