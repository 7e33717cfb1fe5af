/* fsutil.c: atomic writes and directories (see base/fsutil.h). */
#include "base/fsutil.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int mo_afile_open(mo_afile *f, const char *path, mo_error *err) {
  memset(f, 0, sizeof *f);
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

int mo_afile_commit(mo_afile *f, mo_error *err) {
  if (!f->fp) return mo_fail(err, MO_EIO, "%s: not open", f->path);
  int bad = ferror(f->fp) || fflush(f->fp) != 0 || fsync(fileno(f->fp)) != 0;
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
  if (rename(f->tmp, f->path) != 0) {
    e = errno;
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

int mo_is_dir(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

int mo_is_file(const char *path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

int mo_mkdirs(const char *path, mo_error *err) {
  char buf[4096];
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
