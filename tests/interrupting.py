"""Run the railtune command line with a signal sent to itself at a chosen point.

``python interrupting.py POINT N SIGNAL ARGS...`` runs ``railtune ARGS...`` (its
:func:`railtune.cli.main.main`, as ``python -m railtune`` does) and sends the process
``SIGNAL`` (``SIGINT`` or ``SIGTERM``) at the ``N``-th time the run reaches ``POINT``:

``load``
    a problem file being loaded;
``relaxation``
    cvxpy handing the relaxation to Clarabel;
``ipopt``
    an evaluation of the receptance callback, inside IPOPT;
``after-ipopt``
    the first evaluation of the receptance callback after the ``N``-th IPOPT run
    (a CasADi function called by Python, not by IPOPT);
``write``
    halfway through writing an output file (some bytes written).

The signal is sent by the process to itself, so it lands where it is meant to,
however loaded the machine.
"""

import os
import signal
import sys

count = 0
armed = False


def _reached(n, signum):
    global count
    count += 1
    if count == n:
        os.kill(os.getpid(), signum)


def _patch(point, n, signum):
    if point == "load":
        from railtune.problemfile import builder

        load = builder.load_problem

        def loading(*args, **kwargs):
            _reached(n, signum)
            return load(*args, **kwargs)
        builder.load_problem = loading
    elif point == "relaxation":
        import cvxpy

        solve = cvxpy.Problem.solve

        def relaxing(self, *args, **kwargs):
            _reached(n, signum)
            return solve(self, *args, **kwargs)
        cvxpy.Problem.solve = relaxing
    elif point in ("ipopt", "after-ipopt"):
        from railtune.derivatives.callback import ReceptanceCallback
        from railtune.optim import ipopt

        evaluate = ReceptanceCallback.eval_buffer

        def evaluating(self, arg, res):
            global armed
            if point == "ipopt":
                _reached(n, signum)
            elif armed:
                armed = False
                os.kill(os.getpid(), signum)
            return evaluate(self, arg, res)
        ReceptanceCallback.eval_buffer = evaluating
        if point == "after-ipopt":
            run_ipopt = ipopt.run_ipopt

            def running(*args, **kwargs):
                global armed, count
                run = run_ipopt(*args, **kwargs)
                count += 1
                armed = count == n
                return run
            ipopt.run_ipopt = running
            from railtune.calibration import fit
            fit.run_ipopt = running
    elif point == "write":
        from railtune.core import files

        write_atomic = files._write_atomic

        def writing(path, write):
            def halfway(handle):
                handle.write(b"partial ")
                _reached(n, signum)
                write(handle)
            write_atomic(path, halfway)
        files._write_atomic = writing
    else:
        raise SystemExit(f"unknown point {point}")


if __name__ == "__main__":
    point, n, name, *argv = sys.argv[1:]
    _patch(point, int(n), getattr(signal, name))
    from railtune.cli.main import main

    sys.exit(main(argv))
