/* Example: the design optimiser through libfelds — the air coil of 13 W that reaches
 * farthest (docs/design-optimiser.md's known optimum): its outer radius and turns varied,
 * its power limited, from two starts.
 * Build against an installed felds: cc design_optimise.c $(pkg-config --cflags --libs felds) */
#include <felds/felds.h>
#include <stdio.h>

static int failed(const struct felds_error *err)
{
    char msg[1024];
    fprintf(stderr, "%s\n", felds_error_format(err, msg, sizeof msg));
    return 1;
}

int main(void)
{
    static struct felds_config cfg; /* plain data, large: not on the stack */
    struct felds_error err = {0};
    if (felds_config_default(&cfg, &err) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.model=coil", &err) != FELDS_OK ||
        felds_config_set(&cfg, "magnet.coil.r_inner=5mm", &err) != FELDS_OK)
        return failed(&err);
    struct felds_design_problem p;
    felds_design_problem_default(&p);
    p.objective = FELDS_FIGURE_REACH;
    p.starts = 2;
    if (felds_design_variable_parse("magnet.coil.r_outer=10mm:90mm", &p.vars[p.nvars++],
                                    &err) != FELDS_OK ||
        felds_design_variable_parse("magnet.coil.turns=300:5000", &p.vars[p.nvars++], &err) !=
            FELDS_OK ||
        felds_design_constraint_parse("magnet.power<=13W", &p.constraints[p.nconstraints++],
                                      &err) != FELDS_OK)
        return failed(&err);
    struct felds_design_result r;
    int ok = felds_design_optimise(&cfg, &p, NULL, NULL, &r, &err) == FELDS_OK && r.found;
    if (ok)
        printf("best of %d candidates: outer radius %.1f mm, %.0f turns, %.2f W: reach %.2f mm\n",
               r.nhistory, 1e3 * r.best.x[0], r.best.x[1], r.best.figure[FELDS_FIGURE_POWER],
               1e3 * r.best.figure[FELDS_FIGURE_REACH]);
    felds_design_result_free(&r);
    return ok ? 0 : failed(&err);
}
