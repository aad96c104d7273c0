"""A base for objects that hold a resource to release (ROS-free): a PyBullet client, say."""


class Closing:
    """Release with ``close()``, at the end of a ``with`` block, or when collected.

    Subclasses implement ``close()`` so that a second call does nothing.
    """

    def close(self):
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass
