/*
 * fuzz_scene.c: libFuzzer harness of the scene loader, JSON text -> scene
 * (spec) -> model -> simulation data (the buffers sized by the scene).
 * Any input must end in MO_OK or a status with a message: never a crash, a
 * leak, undefined behaviour or a hang.
 */
#include <stddef.h>
#include <stdint.h>

#include "engine/data.h"
#include "engine/model.h"
#include "load/scene.h"
#include "fuzz.h"

static void compile(mo_spec *spec) {
  mo_error err;
  mo_model *m = NULL;
  if (mo_model_build(spec, MO_LEVEL_SCENE, &m, &err) == MO_OK) {
    mo_data *d = NULL;
    if (mo_data_make(m, &d, &err) == MO_OK) mo_data_free(d);
    mo_model_free(m);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_with_spec(data, size, compile);
  return 0;
}
