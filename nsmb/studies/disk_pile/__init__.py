"""A pile of disks in a box (``disk-pile``): the sparse Moreau step, its kernels and the
Anderson-accelerated Gauss–Seidel."""
