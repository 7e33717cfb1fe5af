/* fsutil.c: atomic writes and directories (see base/fsutil.h). */
#define _GNU_SOURCE /* renameat2 */
#include "base/fsutil.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

void mo_afile_clear(mo_afile *f) {
  f->fp = NULL;
  f->unsynced = 0;
  f->tmp[0] = '\0';
}

int mo_afile_open(mo_afile *f, const char *path, mo_error *err) {
  mo_afile_clear(f);
  if (strlen(path) + 16 >= sizeof f->path) return mo_fail(err, MO_EIO, "%s: path too long", path);
  snprintf(f->path, sizeof f->path, "%s", path);
  const char *slash = strrchr(path, '/');
  if (slash)
    snprintf(f->tmp, sizeof f->tmp, "%.*s/.%s.XXXXXX", (int)(slash - path), path, slash + 1);
  else
    snprintf(f->tmp, sizeof f->tmp, ".%s.XXXXXX", path);
  int fd = mkstemp(f->tmp);
  if (fd < 0) {
    int e = errno;
    f->tmp[0] = '\0';
    return mo_fail(err, MO_EIO, "%s: cannot create a temporary file (%s)", path, strerror(e));
  }
  fchmod(fd, 0644);
  f->fp = fdopen(fd, "w");
  if (!f->fp) {
    int e = errno;
    close(fd);
    unlink(f->tmp);
    f->tmp[0] = '\0';
    return mo_fail(err, MO_EIO, "%s: cannot open (%s)", path, strerror(e));
  }
  return MO_OK;
}

int mo_afile_close(mo_afile *f, mo_error *err) {
  if (!f->fp) return mo_fail(err, MO_EIO, "%s: not open", f->path);
  int bad = ferror(f->fp) || fflush(f->fp) != 0 || (!f->unsynced && fsync(fileno(f->fp)) != 0);
  int e = errno;
  if (fclose(f->fp) != 0 && !bad) {
    bad = 1;
    e = errno;
  }
  f->fp = NULL;
  if (bad) {
    unlink(f->tmp);
    f->tmp[0] = '\0';
    return mo_fail(err, MO_EIO, "%s: write failed (%s)", f->path, strerror(e));
  }
  return MO_OK;
}

/* renameat2 with RENAME_EXCHANGE (glibc 2.28, Linux 3.15), where there is one. */
#if defined(__linux__) && defined(__GLIBC__) && defined(RENAME_EXCHANGE)
static int exchange(const char *a, const char *b) { return renameat2(AT_FDCWD, a, AT_FDCWD, b, RENAME_EXCHANGE); }
#else
static int exchange(const char *a, const char *b) {
  (void)a, (void)b;
  errno = ENOSYS;
  return -1;
}
#endif

int mo_move_into_place(const char *tmp, const char *path) {
  struct stat sb;
  if (lstat(path, &sb) == 0 && S_ISREG(sb.st_mode) && exchange(tmp, path) == 0) {
    unlink(tmp); /* the old file, under the temporary name now (if this fails, it stays as a temporary) */
    return 0;
  }
  return rename(tmp, path);
}

int mo_afile_commit(mo_afile *f, mo_error *err) {
  int st = mo_afile_close(f, err);
  if (st != MO_OK) return st;
  if (mo_move_into_place(f->tmp, f->path) != 0) {
    int e = errno;
    unlink(f->tmp);
    f->tmp[0] = '\0';
    return mo_fail(err, MO_EIO, "%s: cannot rename into place (%s)", f->path, strerror(e));
  }
  f->tmp[0] = '\0';
  return MO_OK;
}

void mo_afile_abort(mo_afile *f) {
  if (f->fp) {
    fclose(f->fp);
    f->fp = NULL;
  }
  if (f->tmp[0]) {
    unlink(f->tmp);
    f->tmp[0] = '\0';
  }
}

int mo_write_file(const char *path, const char *data, size_t len, mo_error *err) {
  mo_afile f;
  int st = mo_afile_open(&f, path, err);
  if (st != MO_OK) return st;
  if (len && fwrite(data, 1, len, f.fp) != len) {
    mo_afile_abort(&f);
    return mo_fail(err, MO_EIO, "%s: write failed", path);
  }
  return mo_afile_commit(&f, err);
}

int mo_path_join(char *buf, size_t len, const char *dir, const char *name) {
  int w = snprintf(buf, len, "%s/%s", dir, name);
  return (w < 0 || (size_t)w >= len) ? -1 : 0;
}

int mo_read_file(const char *path, long max_bytes, const char *what, int status, char **out, size_t *len,
                 mo_error *err) {
  *out = NULL;
  *len = 0;
  mo_shown_path_buf pb;
  const char *shown = mo_shown_path(path, &pb);
  FILE *fp = fopen(path, "rb");
  if (!fp) return mo_fail(err, status, "%s: cannot open %s (%s), expected a readable file", shown, what, strerror(errno));
  struct stat st;
  if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
    fclose(fp);
    return mo_fail(err, status, "%s: is not a regular file, expected a %s", shown, what);
  }
  if (st.st_size > max_bytes) {
    fclose(fp);
    return mo_fail(err, status, "%s: %s of %lld bytes, expected at most %ld bytes", shown, what, (long long)st.st_size,
                   max_bytes);
  }
  size_t cap = (size_t)st.st_size + 1, n = 0;
  char *buf = malloc(cap + 1);
  if (!buf) {
    fclose(fp);
    return mo_fail(err, MO_ENOMEM, "%s: out of memory for %zu bytes", shown, cap);
  }
  for (;;) {
    size_t got = fread(buf + n, 1, cap - n, fp);
    n += got;
    if (n < cap) break; /* end of file (or an error, checked below) */
    if ((long)n >= max_bytes) { /* the file grew past the limit while being read */
      free(buf);
      fclose(fp);
      return mo_fail(err, status, "%s: %s larger than %ld bytes, expected at most that", shown, what, max_bytes);
    }
    char *nb = realloc(buf, 2 * cap + 1);
    if (!nb) {
      free(buf);
      fclose(fp);
      return mo_fail(err, MO_ENOMEM, "%s: out of memory", shown);
    }
    buf = nb;
    cap *= 2;
  }
  int bad = ferror(fp);
  fclose(fp);
  if (bad) {
    free(buf);
    return mo_fail(err, MO_EIO, "%s: read error", shown);
  }
  buf[n] = '\0';
  *out = buf;
  *len = n;
  return MO_OK;
}

int mo_is_dir(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

int mo_is_file(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

int mo_mkdirs(const char *path, mo_error *err) {
  char buf[MO_PATH_BUF];
  if (strlen(path) >= sizeof buf) return mo_fail(err, MO_EIO, "%s: path too long", path);
  snprintf(buf, sizeof buf, "%s", path);
  for (char *p = buf + 1; *p; ++p) {
    if (*p != '/') continue;
    *p = '\0';
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
      return mo_fail(err, MO_EIO, "%s: cannot create directory (%s)", buf, strerror(errno));
    *p = '/';
  }
  if (mkdir(buf, 0755) != 0 && errno != EEXIST)
    return mo_fail(err, MO_EIO, "%s: cannot create directory (%s)", buf, strerror(errno));
  if (!mo_is_dir(buf)) return mo_fail(err, MO_EIO, "%s: exists and is not a directory", buf);
  return MO_OK;
}

/* Each component of path fits a file name (NAME_MAX bytes). */
static int components_fit(const char *path) {
  size_t run = 0;
  for (const char *p = path; *p; ++p) {
    run = *p == '/' ? 0 : run + 1;
    if (run > NAME_MAX) return 0;
  }
  return 1;
}

/* Room for the probe's name in the folder: "/.morpho-probe-" and a pid. */
#define PROBE_NAME_MAX 40

/* Try what the run will do in the nearest existing folder: make an entry
 * in it (a folder of this process's own name, so that the ranks of an MPI
 * run, checking the same folder at once, do not meet) and remove it again;
 * access() alone passes for root where the file system refuses (/proc, a
 * read-only mount).  0, or -1 with errno. */
static int probe(const char *existing) {
  char name[MO_PATH_BUF + PROBE_NAME_MAX];
  snprintf(name, sizeof name, "%s/.morpho-probe-%ld", existing, (long)getpid());
  if (mkdir(name, 0700) != 0) return -1;
  return rmdir(name);
}

/* The nearest existing folder's checks: a folder, writable, and a probe. */
static int check_existing(const char *buf, const struct stat *st, const char *what, mo_error *err) {
  mo_shown_path_buf pb;
  const char *shown = mo_shown_path(buf, &pb);
  if (!S_ISDIR(st->st_mode))
    return mo_fail(err, MO_EARG, "%s: %s exists and is not a folder, expected a folder for the outputs", what, shown);
  if (access(buf, W_OK | X_OK) != 0)
    return mo_fail(err, MO_EARG, "%s: %s is not writable (%s), expected a folder the outputs can go in", what, shown,
                   strerror(errno));
  if (probe(buf) != 0)
    return mo_fail(err, MO_EARG, "%s: nothing can be created in %s (%s), expected a folder the outputs can go in", what,
                   shown, strerror(errno));
  return MO_OK;
}

int mo_check_out_dir(const char *dir, const char *what, mo_error *err) {
  char buf[MO_PATH_BUF];
  mo_shown_path_buf pb;
  if (strlen(dir) + MO_OUT_NAME_RESERVE >= sizeof buf)
    return mo_fail(err, MO_EARG, "%s: %s of %zu characters, expected a path of at most %zu", what, mo_shown_path(dir, &pb),
                   strlen(dir), sizeof buf - MO_OUT_NAME_RESERVE - 1);
  if (!components_fit(dir))
    return mo_fail(err, MO_EARG, "%s: %.200s...: a name in the path is longer than %d bytes, expected shorter names", what,
                   dir, NAME_MAX);
  snprintf(buf, sizeof buf, "%s", dir);
  struct stat st;
  /* the folder itself, or the nearest existing folder above it, must take new files */
  for (;;) {
    if (stat(buf, &st) == 0) return check_existing(buf, &st, what, err);
    int e = errno;
    if (e != ENOENT)
      return mo_fail(err, MO_EARG, "%s: %s: %s, expected a folder for the outputs", what, mo_shown_path(buf, &pb), strerror(e));
    char *slash = strrchr(buf, '/');
    while (slash && slash > buf && slash[1] == '\0') { /* a trailing slash */
      *slash = '\0';
      slash = strrchr(buf, '/');
    }
    if (!slash) {
      snprintf(buf, sizeof buf, ".");
      continue;
    }
    if (slash == buf) slash[1] = '\0';
    else *slash = '\0';
  }
}

size_t mo_bom_length(const char *text, size_t len) { return len >= 3 && !memcmp(text, "\xef\xbb\xbf", 3) ? 3 : 0; }
