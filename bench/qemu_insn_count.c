/* A qemu TCG plugin that counts the guest instructions a program executes
 * and prints the total to stderr when it exits ("qemu instructions N").
 *
 * Why a plugin: qemu's exec trace with one instruction per block
 * (-singlestep -d nochain,exec) writes a line per instruction, which is
 * fine for 20 plan steps and impossible for a model selection's ~10^10
 * instructions. An inline add per translated block costs the emulation
 * little and gives the same count: 13,589 instructions per armhf plan step
 * by both methods.
 *
 * Debian packages no qemu-plugin.h, so the few entry points used are
 * declared here as qemu 7.2 (plugin API version 1) defines them; qemu-arm
 * and qemu-x86_64 export them to the plugins they load.
 *
 * Usage: qemu-arm -plugin ./qemu_insn_count.so PROGRAM ARGS... */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define EXPORTED __attribute__((visibility("default")))

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
typedef struct {
  const char* target_name;
  struct {
    int min;
    int cur;
  } version;
  bool system_emulation;
} qemu_info_t;
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);

void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);

EXPORTED int qemu_plugin_version = 1;

/* One counter: corvid's measured programs run the counted work on one
 * thread (qemu's inline ops are not atomic across vCPUs). */
static uint64_t executed;

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &executed, qemu_plugin_tb_n_insns(tb));
}

static void on_exit_report(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  fprintf(stderr, "qemu instructions %" PRIu64 "\n", executed);
}

EXPORTED int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc, char** argv) {
  (void)argv;
  if (info->version.min > qemu_plugin_version || argc != 0) {
    fprintf(stderr, "qemu_insn_count: needs plugin API version 1 and takes no arguments\n");
    return 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit_report, NULL);
  return 0;
}
