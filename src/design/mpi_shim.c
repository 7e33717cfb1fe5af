/*
 * design/mpi_shim.c: the MPI module, lib/morpho/morpho-mpi.so (see
 * design/mpi_api.h).  Each entry is one MPI call on MPI_COMM_WORLD; the
 * module holds no state and no morpho code (an isend's request lives in
 * memory the caller gets back and test frees).
 */
#define _POSIX_C_SOURCE 200809L /* setenv */
#include <mpi.h>
#include <stdlib.h>
#include <string.h>

#include "design/mpi_api.h"

static MPI_Datatype datatype(int type) { return type == MO_MPI_INT ? MPI_INT : type == MO_MPI_LONG ? MPI_LONG : MPI_CHAR; }

static int any_source(int src) { return src == MO_MPI_ANY ? MPI_ANY_SOURCE : src; }

static int any_tag(int tag) { return tag == MO_MPI_ANY ? MPI_ANY_TAG : tag; }

/* On one node, Open MPI's ob1 over shared memory carries every message;
 * left to itself, MPI_Init also probes the fabric transports of the cm
 * layer (libfabric, PSM), which took 0.2 s of each 2-rank start on the
 * development machine (0.27 s against 0.47 s for a 4-point sweep).  So,
 * when mpirun says every rank is on this node and the user named no PML
 * (mpirun --mca pml sets OMPI_MCA_pml), ob1 is chosen.  Across nodes the
 * defaults stay: the fabric is then the user's and the site's choice. */
static void prefer_ob1_on_one_node(void) {
  const char *size = getenv("OMPI_COMM_WORLD_SIZE"), *local = getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
  if (size && local && strcmp(size, local) == 0 && !getenv("OMPI_MCA_pml")) setenv("OMPI_MCA_pml", "ob1", 0);
}

static int shim_init(int *argc, char ***argv) {
  prefer_ob1_on_one_node();
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) return -1;
  if (provided >= MPI_THREAD_FUNNELED) return 0;
  MPI_Finalize();
  return 1;
}

static int shim_active(void) {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  if (init) MPI_Finalized(&fin);
  return init && !fin;
}

static void shim_finalize(void) { MPI_Finalize(); }

static void shim_abort(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

static int shim_rank(void) {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

static int shim_size(void) {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

static void shim_bcast(void *buf, int count, int type, int root) { MPI_Bcast(buf, count, datatype(type), root, MPI_COMM_WORLD); }

static void shim_send(const void *buf, int count, int type, int dest, int tag) {
  MPI_Send(buf, count, datatype(type), dest, tag, MPI_COMM_WORLD);
}

static void shim_recv(void *buf, int count, int type, int src, int tag) {
  MPI_Recv(buf, count, datatype(type), any_source(src), any_tag(tag), MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

static void *shim_isend(const void *buf, int count, int type, int dest, int tag) {
  MPI_Request *r = malloc(sizeof *r);
  if (r && MPI_Isend(buf, count, datatype(type), dest, tag, MPI_COMM_WORLD, r) != MPI_SUCCESS) {
    free(r);
    r = NULL;
  }
  return r;
}

/* A failed test counts as complete (MPI's default handler has aborted by then anyway), so
 * that a drain of the sends cannot loop on it forever. */
static int shim_test(void *request) {
  int done = 0;
  if (MPI_Test((MPI_Request *)request, &done, MPI_STATUS_IGNORE) != MPI_SUCCESS) done = 1;
  if (done) free(request);
  return done;
}

static int shim_iprobe(int src, int tag, int *source, int *tag_out, int *bytes) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(any_source(src), any_tag(tag), MPI_COMM_WORLD, &flag, &st);
  if (!flag) return 0;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  *source = st.MPI_SOURCE;
  *tag_out = st.MPI_TAG;
  *bytes = n;
  return 1;
}

static void shim_allreduce_max(const int *in, int *out) { MPI_Allreduce(in, out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD); }

static const mo_mpi_api api = {MO_MPI_API_VERSION, shim_init,  shim_active, shim_finalize, shim_abort,
                               shim_rank,          shim_size,  shim_bcast,  shim_send,     shim_recv,
                               shim_isend,         shim_test,  shim_iprobe, shim_allreduce_max};

__attribute__((visibility("default"))) const mo_mpi_api *mo_mpi_api_get(void) { return &api; }
