/* Memory map of the QEMU machine mps2-an386 (Arm MPS2 FPGA image AN386, Cortex-M4):
 * ZBT SSRAM1 at 0x0000_0000 (4 MiB, code; the vector table must be at its start, as
 * VTOR resets to 0) and ZBT SSRAM2/3 at 0x2000_0000 (4 MiB, data + stack).
 * Checked with `info mtree` in the QEMU 7.2 monitor. Another board: replace this file. */
MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
