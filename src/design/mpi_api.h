/*
 * design/mpi_api.h: the MPI calls that design/mpi.c makes, as a table that
 * the MPI module (design/mpi_shim.c, built as lib/morpho/morpho-mpi.so
 * and the only code linked against the MPI library) fills.
 *
 * Why a module: linking Open MPI into the tool and libmorpho.so loads six
 * more shared libraries into every process, MPI or not, which cost 1.2 ms
 * of CPU and 1.9 ms of wall time per start (`perf stat -r 40 morpho
 * --version`: 164 page faults against 81).  Now mpi.c opens the module
 * with dlopen only when the process was started by mpirun (or srun).
 * Handles are plain ints, so this header needs no mpi.h: the datatypes
 * are MO_MPI_INT / CHAR / LONG, MO_MPI_ANY is MPI_ANY_SOURCE and
 * MPI_ANY_TAG, and the communicator is always MPI_COMM_WORLD.
 */
#ifndef MORPHO_DESIGN_MPI_API_H
#define MORPHO_DESIGN_MPI_API_H

/** Raise when the table changes; mpi.c refuses a module of another version. */
#define MO_MPI_API_VERSION 2
/** The module's file name and the symbol that returns its table. */
#define MO_MPI_MODULE "morpho-mpi.so"
#define MO_MPI_API_SYMBOL "mo_mpi_api_get"

enum { MO_MPI_INT, MO_MPI_CHAR, MO_MPI_LONG };
#define MO_MPI_ANY (-1)

typedef struct mo_mpi_api {
  int version; /**< MO_MPI_API_VERSION */
  /** MPI_Init_thread with MPI_THREAD_FUNNELED: 0, 1 if the library lacks that thread support
   *  (it is then finalised again), -1 if it failed. */
  int (*init)(int *argc, char ***argv);
  int (*active)(void); /**< initialised and not finalised */
  void (*finalize)(void);
  void (*abort)(int code);
  int (*rank)(void);
  int (*size)(void);
  void (*bcast)(void *buf, int count, int type, int root);
  void (*send)(const void *buf, int count, int type, int dest, int tag);
  void (*recv)(void *buf, int count, int type, int src, int tag);
  /** MPI_Isend: the request (to pass to test), NULL if it could not be started.  buf must
   *  stay as it is until test says the send is complete. */
  void *(*isend)(const void *buf, int count, int type, int dest, int tag);
  /** MPI_Test of an isend's request: 1 (and the request freed) once the send is complete. */
  int (*test)(void *request);
  /** MPI_Iprobe: 1 if a message from src (or MO_MPI_ANY) with tag (or MO_MPI_ANY) waits,
   *  with its source, tag and size in bytes; else 0. */
  int (*iprobe)(int src, int tag, int *source, int *tag_out, int *bytes);
  void (*allreduce_max)(const int *in, int *out); /**< one int, MPI_MAX */
} mo_mpi_api;

typedef const mo_mpi_api *(*mo_mpi_api_fn)(void);

/** The module's entry (design/mpi_shim.c), found by dlsym under MO_MPI_API_SYMBOL. */
const mo_mpi_api *mo_mpi_api_get(void);

#endif
