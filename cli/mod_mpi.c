/* felds CLI — the MPI module: felds montecarlo's processes under mpirun, through Open MPI.
 * Loaded by cmd_sweep.c only when the process was started by mpirun (felds/module.h), so
 * that every other run of felds starts without libmpi. */
#include "felds/export.h"
#include "felds/study.h"

#include <mpi.h>
#include <string.h>

FELDS_BEGIN_DECLS
void felds_mpi_module_begin(struct felds_study_processes *p);
void felds_mpi_module_end(void);
FELDS_END_DECLS

static void collect(double *rec, int n, int *failed, int *stop, void *user)
{
    static double all[FELDS_STUDY_MAX_BATCH * FELDS_STUDY_RECORD];
    int flags[2] = {-*failed, *stop}, any[2];
    (void)user;
    MPI_Reduce(rec, all, n * FELDS_STUDY_RECORD, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);
    MPI_Allreduce(flags, any, 2, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    memcpy(rec, all, sizeof(double) * (size_t)(n * FELDS_STUDY_RECORD));
    *failed = -any[0], *stop = any[1];
}

static void share(int *value, void *user)
{
    (void)user;
    MPI_Bcast(value, 1, MPI_INT, 0, MPI_COMM_WORLD);
}

void felds_mpi_module_begin(struct felds_study_processes *p)
{
    MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, &p->rank);
    MPI_Comm_size(MPI_COMM_WORLD, &p->size);
    p->collect = collect, p->share = share;
}

void felds_mpi_module_end(void)
{
    MPI_Finalize();
}
