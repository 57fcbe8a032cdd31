# SPDX-License-Identifier: GPL-3.0-or-later
# Regenerates kernels/tsr_quadrature.h: refines the Dunavant rules with mpmath (python3 kernels/refine_quadrature.py).
# Refine Dunavant-structured symmetric triangle rules to full precision with mpmath.
import mpmath as mp
mp.mp.dps = 50
from math import factorial

def points(params, structure):
    # structure: list of orbit types: 'S3', 'S21', 'S111'
    pts=[]; i=0
    for o in structure:
        if o=='S3':
            w=params[i]; i+=1
            pts.append((w, mp.mpf(1)/3, mp.mpf(1)/3, mp.mpf(1)/3))
        elif o=='S21':
            w,a=params[i],params[i+1]; i+=2
            b=(1-a)/2
            for p in [(a,b,b),(b,a,b),(b,b,a)]: pts.append((w,)+p)
        else:
            w,a,b=params[i],params[i+1],params[i+2]; i+=3
            c=1-a-b
            for p in [(a,b,c),(a,c,b),(b,a,c),(b,c,a),(c,a,b),(c,b,a)]: pts.append((w,)+p)
    return pts

def residuals(params, structure, deg):
    pts=points(params,structure)
    r=[]
    for i in range(deg+1):
        for j in range(deg+1-i):
            exact = mp.mpf(2*factorial(i)*factorial(j))/factorial(i+j+2)  # int over ref triangle / area(1/2) -> mean *... 
            # rule: int_T f dA = A * sum w f ; ref triangle area 1/2: int u^i v^j = i! j!/(i+j+2)!
            val = mp.mpf(1)/2*sum(p[0]*p[2]**i*p[3]**j for p in pts)
            r.append(val - exact/2)
    return r

def refine(params, structure, deg):
    params=[mp.mpf(x) for x in params]
    for it in range(60):
        r=residuals(params,structure,deg)
        n=len(params); m=len(r)
        J=mp.matrix(m,n)
        h=mp.mpf(10)**-25
        for k in range(n):
            pp=list(params); pp[k]+=h
            rk=residuals(pp,structure,deg)
            for i in range(m): J[i,k]=(rk[i]-r[i])/h
        JT=J.T
        step=mp.lu_solve(JT*J, JT*mp.matrix(r))
        params=[params[k]-step[k] for k in range(n)]
        if max(abs(x) for x in r) < mp.mpf(10)**-40: break
    return params, max(abs(x) for x in residuals(params,structure,deg))

rules = {
 4: (['S21','S21'], [0.223381589678011,0.108103018168070, 0.109951743655322,0.816847572980459]),
 6: (['S21','S21','S111'], [0.116786275726379,0.501426509658179, 0.050844906370207,0.873821971016996, 0.082851075618374,0.053145049844817,0.310352451033784]),
 8: (['S3','S21','S21','S21','S111'], [0.144315607677787, 0.095091634267285,0.081414823414554, 0.103217370534718,0.658861384496480, 0.032458497623198,0.898905543365938, 0.027230314174435,0.008394777409958,0.263112829634638]),
 10:(['S3','S21','S21','S111','S111','S111'], [0.090817990382754, 0.036725957756467,0.028844733232685, 0.045321059435528,0.781036849029926, 0.072757916845420,0.141707219414880,0.307939838764121, 0.028327242531057,0.025003534762686,0.246672560639903, 0.009421666963733,0.009540815400299,0.066803251012200]),
}
for deg,(st,p0) in rules.items():
    p,res=refine(p0,st,deg)
    pts=points(p,st)
    print("// degree",deg,"points",len(pts),"residual",mp.nstr(res,3), "min weight", mp.nstr(min(x[0] for x in pts),5))
    for w,a,b,c in pts:
        print("  {%s, %s, %s}," % (mp.nstr(a,20,strip_zeros=False), mp.nstr(b,20,strip_zeros=False), mp.nstr(w,20,strip_zeros=False)))

# ---- emit the shared header ----
out=[]
out.append("/* Symmetric Gauss quadrature rules on the triangle with positive weights and all points")
out.append(" * inside, of polynomial degree 2, 4, 6, 8 and 10 (D. A. Dunavant, \"High degree efficient")
out.append(" * symmetrical Gaussian quadrature rules for the triangle\", IJNME 21, 1985: 3, 6, 12, 16 and")
out.append(" * 25 points). Dunavant's published digits were refined here by Newton iterations on the")
out.append(" * moment equations in 50-digit arithmetic, so each rule integrates every polynomial of its")
out.append(" * degree exactly up to double rounding (tests/test_quadrature.c checks all monomials).")
out.append(" *")
out.append(" * A point is (u, v, w): position a + u (b - a) + v (c - a) in triangle (a, b, c), weight w;")
out.append(" * the weights of a rule sum to 1, so  integral over T of f = area(T) * sum_q w_q f(p_q).")
out.append(" * Shared by the host (C) and the kernels (OpenCL C): keep it plain C99. */")
out.append("#ifndef TSR_QUADRATURE_H")
out.append("#define TSR_QUADRATURE_H")
out.append("")
out.append("#if defined(TSR_OPENCL)")
out.append("#define TSR_QCONST __constant")
out.append("#else")
out.append("#define TSR_QCONST static const")
out.append("#endif")
out.append("")
out.append("TSR_QCONST double tsr_quad_deg2[3][3] = {")
out.append("  {0.16666666666666666667, 0.16666666666666666667, 0.33333333333333333333},")
out.append("  {0.66666666666666666667, 0.16666666666666666667, 0.33333333333333333333},")
out.append("  {0.16666666666666666667, 0.66666666666666666667, 0.33333333333333333333},")
out.append("};")
for deg,(st,p0) in rules.items():
    p,res=refine(p0,st,deg)
    pts=points(p,st)
    out.append("")
    out.append("TSR_QCONST double tsr_quad_deg%d[%d][3] = {" % (deg, len(pts)))
    for w,a,b,c in pts:
        # barycentric (a,b,c) for vertices (A,B,C): p = A + b (B-A) + c (C-A)
        out.append("  {%s, %s, %s}," % (mp.nstr(b,21,strip_zeros=False), mp.nstr(c,21,strip_zeros=False), mp.nstr(w,21,strip_zeros=False)))
    out.append("};")
out.append("")
out.append("/* Number of points of the rule of degree d (d even, 2..10). */")
out.append("#define TSR_QUAD_POINTS(d) ((d) <= 2 ? 3 : (d) <= 4 ? 6 : (d) <= 6 ? 12 : (d) <= 8 ? 16 : 25)")
out.append("")
out.append("#endif")
open(__import__('os').path.join(__import__('os').path.dirname(__import__('os').path.abspath(__file__)),'tsr_quadrature.h'),'w').write("\n".join(out)+"\n")
