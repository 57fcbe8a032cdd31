/* SPDX-License-Identifier: GPL-3.0-or-later */
/* `tessera devices`: the OpenCL platforms and devices, and which one `auto` would pick. */
#include <string.h>

#include "cli.h"

int cmd_devices(int argc, char **argv) {
  cli_options o = {0};
  for (int i = 0; i < argc; ++i) {
    int r = cli_common_option(argc, argv, &i, &o);
    if (r < 0) return CLI_USAGE;
    if (r) continue;
    if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
      printf("usage: tessera devices [--cl-device SEL]\n  Lists OpenCL devices as P:D [flat index] platform / device.\n");
      return CLI_OK;
    }
    cli_error("devices: unknown argument %s", argv[i]);
    return CLI_USAGE;
  }
  char buf[16384];
  int n = tsr_device_list(buf, sizeof buf);
  printf("cpu  C reference path (always available)\n");
  if (n == 0)
    printf("no OpenCL devices (none installed, or built without OpenCL)\n");
  else
    fputs(buf, stdout);
  tsr_device *dev;
  tsr_error e;
  o.device.kind = o.device.selector ? TSR_DEVICE_OPENCL : TSR_DEVICE_AUTO;
  if (tsr_device_open(&o.device, &dev, &e)) return cli_fail(&e);
  printf("selected: %s\n", tsr_device_description(dev));
  tsr_device_close(dev);
  return CLI_OK;
}
