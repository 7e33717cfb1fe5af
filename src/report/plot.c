/* report/plot.c: gnuplot rendering (see report/plot.h). */
#include "report/plot.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/fsutil.h"
#include "base/hooks.h"
#include "base/strbuf.h"

int mo_plot_available(void) {
  const char *path = getenv("PATH");
  if (!path) return 0;
  char buf[4096];
  const char *p = path;
  while (*p) {
    const char *colon = strchr(p, ':');
    size_t n = colon ? (size_t)(colon - p) : strlen(p);
    snprintf(buf, sizeof buf, "%.*s/gnuplot", (int)n, p);
    if (access(buf, X_OK) == 0) return 1;
    if (!colon) break;
    p = colon + 1;
  }
  return 0;
}

/* The gnuplot script into fd (closed here): the PNG terminal, the
 * temporary image, the caller's script.  0, or -1 on a write error. */
static int write_script(int fd, const char *image, int width, int height, const char *script) {
  mo_strbuf b = {0};
  mo_sb_printf(&b, "set terminal pngcairo size %d,%d enhanced font 'DejaVu Sans,11'\nset output '%s'\n%s\nunset output\n",
               width, height, image, script);
  int bad = b.oom;
  for (size_t off = 0; !bad && off < b.n;) {
    ssize_t w = write(fd, mo_sb_str(&b) + off, b.n - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) bad = 1;
    else off += (size_t)w;
  }
  mo_sb_free(&b);
  if (close(fd) != 0) bad = 1;
  return bad ? -1 : 0;
}

/* The folder and file name of a path ("." when it has no folder). */
static void split_path(const char *path, char *dir, size_t ndir, char *base, size_t nbase) {
  const char *slash = strrchr(path, '/');
  if (slash) {
    snprintf(dir, ndir, "%.*s", (int)(slash - path), path);
    snprintf(base, nbase, "%s", slash + 1);
  } else {
    snprintf(dir, ndir, ".");
    snprintf(base, nbase, "%s", path);
  }
}

/* Run gnuplot on the script sbase in dir, its output (truncated) into log;
 * its exit status, or -1 if it could not be run. */
static int run_gnuplot(const char *dir, const char *sbase, char *log, size_t nlog, size_t *used) {
  int pfd[2];
  *used = 0;
  log[0] = '\0';
  if (pipe(pfd) != 0) return -1;
  pid_t pid = fork();
  if (pid == 0) {
    dup2(pfd[1], STDOUT_FILENO);
    dup2(pfd[1], STDERR_FILENO);
    close(pfd[0]);
    close(pfd[1]);
    if (chdir(dir) != 0) _exit(126);
    execlp("gnuplot", "gnuplot", sbase, (char *)NULL);
    _exit(127);
  }
  close(pfd[1]);
  char chunk[512];
  ssize_t got;
  while ((got = read(pfd[0], chunk, sizeof chunk)) > 0) {
    size_t take = (size_t)got;
    if (take > nlog - 1 - *used) take = nlog - 1 - *used;
    memcpy(log + *used, chunk, take);
    *used += take;
  }
  log[*used] = '\0';
  close(pfd[0]);
  int wst = 0, rc = -1;
  if (pid > 0 && waitpid(pid, &wst, 0) == pid && WIFEXITED(wst)) rc = WEXITSTATUS(wst);
  return rc;
}

/* gnuplot's messages on one line. */
static void one_line(char *log) {
  for (char *q = log; *q; ++q)
    if (*q == '\n') *q = ' ';
}

int mo_plot(const char *png_path, int width, int height, const char *script, const mo_hooks *hooks, mo_error *err) {
  if (!mo_plot_available()) return mo_fail(err, MO_EPLOT, "gnuplot not found on PATH: %s skipped", png_path);
  char dir[4096], base[1024];
  split_path(png_path, dir, sizeof dir, base, sizeof base);
  /* temporary image and script next to the target */
  mo_afile img;
  int st = mo_afile_open(&img, png_path, err);
  if (st != MO_OK) return st;
  fclose(img.fp);
  img.fp = NULL;
  char spath[8192];
  snprintf(spath, sizeof spath, "%s/.%s.gp.XXXXXX", dir, base);
  int fd = mkstemp(spath);
  if (fd < 0) {
    mo_afile_abort(&img);
    return mo_fail(err, MO_EIO, "%s: cannot create a temporary script (%s)", png_path, strerror(errno));
  }
  const char *tmpbase = strrchr(img.tmp, '/');
  tmpbase = tmpbase ? tmpbase + 1 : img.tmp;
  if (write_script(fd, tmpbase, width, height, script) != 0) {
    unlink(spath);
    mo_afile_abort(&img);
    return mo_fail(err, MO_EIO, "%s: cannot write the script", png_path);
  }
  char log[2048];
  size_t used;
  int rc = run_gnuplot(dir, strrchr(spath, '/') + 1, log, sizeof log, &used);
  unlink(spath);
  struct stat sb;
  if (rc != 0 || stat(img.tmp, &sb) != 0 || sb.st_size == 0) {
    mo_afile_abort(&img);
    const char *msg = log;
    while (*msg == '\n' || *msg == ' ') ++msg;
    one_line(log);
    return mo_fail(err, MO_EPLOT, "%s: gnuplot failed: %s", png_path, *msg ? msg : (rc == -1 ? "it could not be run, or was killed" : "no output"));
  }
  if (used) {
    one_line(log);
    mo_log(hooks, MO_LOG_WARNING, "gnuplot (%s): %s", base, log);
  }
  if (rename(img.tmp, img.path) != 0) {
    mo_afile_abort(&img);
    return mo_fail(err, MO_EIO, "%s: cannot rename into place (%s)", png_path, strerror(errno));
  }
  img.tmp[0] = '\0';
  return MO_OK;
}
