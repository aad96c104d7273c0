"""Statistics of a sweep's results table: intervals per group, paired ratios (ROS-free).

A sweep (``ros2 run absmc_bringup sweep``) writes ``results.csv``, one row per cell: the
cell's hash, status, scenario, controller, seed, one column per swept parameter
(``param:<section>.<name>``) and one per scalar metric (``per_joint.<joint>.<metric>``,
``per_arm.<side>.<metric>``, ``box.<metric>``). Cells that differ only in their seed form a
*group*; the summary gives per group and metric the count, mean, sample standard deviation
and the 95 % Student-t interval of the mean. A paired comparison takes, for each seed, the
ratio of one controller's metric to a baseline's in the same configuration, and gives the
geometric mean of those ratios with its 95 % interval (a t-interval on log ratios).

The t quantile is computed here (regularized incomplete beta by continued fraction, then
bisection), so the project needs no SciPy for it; it matches tables to 1e-9.
"""

import csv
import math

from absmc_analysis.errors import AnalysisError

STATUS_OK = 'ok'
PARAM_PREFIX = 'param:'
METRIC_GROUPS = ('per_joint', 'per_arm', 'box')
# Columns every results table has, before the parameter and metric columns.
BASE_COLUMNS = ('cell', 'status', 'scenario', 'controller', 'seed', 'elapsed_s', 'error')
CONFIDENCE = 0.95


def _beta_continued_fraction(a, b, x):
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    result = d
    for m in range(1, 300):
        for numerator in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                          -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            result *= c * d
        if abs(c * d - 1.0) < 1e-15:
            break
    return result


def _regularized_beta(a, b, x):
    """I_x(a, b) for 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                 + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _beta_continued_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _beta_continued_fraction(b, a, 1.0 - x) / b


def t_cdf(t, df):
    """Student t distribution function at t with df degrees of freedom."""
    tail = 0.5 * _regularized_beta(0.5 * df, 0.5, df / (df + t * t))
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p, df):
    """The p quantile (0.5 <= p < 1) of Student's t with df >= 1 degrees of freedom."""
    if not 0.5 <= p < 1.0 or df < 1:
        raise ValueError(f't_quantile: p = {p!r}, df = {df!r}; expected 0.5 <= p < 1, df >= 1')
    low, high = 0.0, 1.0
    while t_cdf(high, df) < p:
        high *= 2.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        if t_cdf(middle, df) < p:
            low = middle
        else:
            high = middle
        if high - low <= 1e-12 * high:
            break
    return 0.5 * (low + high)


def interval(values, confidence=CONFIDENCE):
    """Count, mean, sample std and the t-interval of the mean of finite values.

    Returns
    -------
    dict
        ``n, mean, std, low, high``; std and the interval are None below two values, every
        statistic is None without values.
    """
    values = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    n = len(values)
    result = {'n': n, 'mean': None, 'std': None, 'low': None, 'high': None}
    if n == 0:
        return result
    mean = math.fsum(values) / n
    result['mean'] = mean
    if n >= 2:
        std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1))
        half = t_quantile(0.5 + confidence / 2.0, n - 1) * std / math.sqrt(n)
        result.update(std=std, low=mean - half, high=mean + half)
    return result


# --- results tables ------------------------------------------------------------------------
def metric_columns(document):
    """Scalar metrics of a metrics.json document as {column: value} (None kept)."""
    columns = {}
    for group in METRIC_GROUPS:
        items = document.get(group) or {}
        if group == 'box':
            items = {'': items}
        for name, metrics in items.items():
            prefix = f'{group}.{name}.' if name else f'{group}.'
            for metric, value in metrics.items():
                if value is None or (isinstance(value, (int, float))
                                     and not isinstance(value, bool)):
                    columns[prefix + metric] = value
    return columns


def read_table(path):
    """Rows of a results.csv as dicts: metrics as floats (None when empty), the rest text.

    Raises
    ------
    AnalysisError
        When the file is missing or lacks the results columns.
    """
    try:
        with open(path, encoding='utf-8', newline='') as stream:
            reader = csv.DictReader(stream)
            columns = list(reader.fieldnames or [])
            rows = list(reader)
    except OSError as error:
        raise AnalysisError(f'cannot read sweep results {str(path)!r}: {error.strerror}') \
            from None
    missing = [c for c in BASE_COLUMNS if c not in columns]
    if missing:
        raise AnalysisError(f'{str(path)!r} is not a sweep results table: no column '
                            f'{missing[0]!r}')
    metrics = [c for c in columns if c.split('.')[0] in METRIC_GROUPS]
    for row in rows:
        for column in metrics:
            text = row[column]
            row[column] = float(text) if text not in ('', None) else None
    return rows, columns, metrics


def parameter_columns(columns):
    """The swept-parameter columns of a results table."""
    return [c for c in columns if c.startswith(PARAM_PREFIX)]


def group_key(row, parameters, with_controller=True):
    """What identifies a row's group: scenario, (controller,) parameter values."""
    key = (row['scenario'],) + ((row['controller'],) if with_controller else ())
    return key + tuple(row[p] for p in parameters)


def summary(rows, columns, metrics):
    """Per group (cells alike but for the seed) and metric: the interval of the mean.

    Only cells with status ``ok`` count; ``excluded`` says how many of the group's cells
    did not (failed or not valid). A metric without a value in the group has no row.

    Returns
    -------
    list of dict
        ``scenario, controller, <parameters>, metric, n, excluded, mean, std, low, high``.
    """
    parameters = parameter_columns(columns)
    groups = {}
    for row in rows:
        groups.setdefault(group_key(row, parameters), []).append(row)
    result = []
    for key, members in groups.items():
        good = [r for r in members if r['status'] == STATUS_OK]
        head = dict(zip(['scenario', 'controller'] + parameters, key))
        for metric in metrics:
            values = [r[metric] for r in good if r[metric] is not None]
            if not values:
                continue
            stats = interval(values)
            result.append(dict(head, metric=metric, excluded=len(members) - len(good),
                               **stats))
    return result


def paired(rows, columns, metrics, baseline):
    """Per controller other than ``baseline``, configuration and metric: the paired ratio.

    Pairs are cells of the same scenario, parameters and seed, both ``ok``; a pair whose
    values are not both positive is left out (a log ratio needs them).

    Returns
    -------
    list of dict
        ``scenario, controller, baseline, <parameters>, metric, pairs, ratio, low, high``:
        the geometric mean of controller / baseline and its 95 % interval (None below two
        pairs).

    Raises
    ------
    AnalysisError
        When no cell has the baseline controller.
    """
    parameters = parameter_columns(columns)
    good = [r for r in rows if r['status'] == STATUS_OK]
    if not any(r['controller'] == baseline for r in good):
        found = sorted({r['controller'] for r in good})
        raise AnalysisError(f'baseline controller {baseline!r} has no successful cell; '
                            'expected one of: ' + (', '.join(found) or 'none'))
    by_seed = {}
    for row in good:
        config = group_key(row, parameters, with_controller=False)
        by_seed.setdefault((config, row['controller']), {})[row['seed']] = row
    result = []
    for (config, controller), cells in by_seed.items():
        reference = by_seed.get((config, baseline))
        if controller == baseline or reference is None:
            continue
        head = dict(zip(['scenario'] + parameters, (config[0],) + config[1:]),
                    controller=controller, baseline=baseline)
        for metric in metrics:
            logs = []
            for seed, row in cells.items():
                other = reference.get(seed)
                a = row[metric]
                b = None if other is None else other[metric]
                if a is not None and b is not None and a > 0 and b > 0:
                    logs.append(math.log(a / b))
            if not logs:
                continue
            stats = interval(logs)
            result.append(dict(
                head, metric=metric, pairs=stats['n'], ratio=math.exp(stats['mean']),
                low=None if stats['low'] is None else math.exp(stats['low']),
                high=None if stats['high'] is None else math.exp(stats['high'])))
    return result


def format_number(value):
    """A statistic for a table: 4 significant digits, '-' for None."""
    return '-' if value is None else f'{value:.4g}'


def summary_markdown(summary_rows, parameters, metrics=None):
    """The summary as a Markdown table (only ``metrics`` names when given)."""
    header = ['scenario', 'controller'] + [p[len(PARAM_PREFIX):]
                                           for p in parameters]
    header += ['metric', 'n', 'mean', 'std', '95 % interval']
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    for row in summary_rows:
        if metrics and row['metric'].rsplit('.', 1)[-1] not in metrics:
            continue
        low, high = format_number(row['low']), format_number(
            row['high'])
        cells = [row['scenario'], row['controller']] + [str(row[p]) for p in parameters]
        cells += [row['metric'], str(row['n']) + (f' (+{row["excluded"]} excluded)'
                                                  if row['excluded'] else ''),
                  format_number(row['mean']),
                  format_number(row['std']),
                  '-' if row['low'] is None else f'[{low}, {high}]']
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def write_rows(path, rows, columns):
    """Write dict rows as CSV with these columns (None as empty)."""
    with open(path, 'w', encoding='utf-8', newline='') as stream:
        writer = csv.DictWriter(stream, columns, extrasaction='ignore')
        writer.writeheader()
        for row in rows:
            writer.writerow({c: ('' if row.get(c) is None else row.get(c)) for c in columns})
