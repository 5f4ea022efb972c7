"""The report's interactive comparison: one Case at a time, its reference against one model.

The reader picks a Case and a model. The canvas shows the model, the reference, or a wipe (a slider
divides the image: reference on the left, model on the right); a button toggles between reference
and model. It is tone-mapped as the thumbnails are (``scenes.preview``: negative values clipped,
Reinhard's x / (1 + x), sRGB, 8 bits) at the reference's exposure times 2^EV, EV in stops from the
exposure slider (+1 EV doubles the linear value that enters the tone map). Hovering a pixel shows
its reference and model R, G, B in the Case's units (``plots.radiance_unit``) and the signed
relative error of the luminance-like value, (Y(m) − Y(r)) / Y(r), as on the heat maps. A pixel
without a value (NaN: not scored, masked, outside the view) is drawn as a grey checker and read
as "no value".

Data: per Case, the linear radiance of the reference, and of every model with an image of the
reference's shape its difference from the reference (model − reference, so that the relative error
shown keeps float16's precision, ≈0.05 % of the error itself, where two rounded radiances would lose
0.05 % of the radiance), each times the reference's exposure (typical values lie near 1, where
float16 is finest; clipped to ±65504, float16's largest), as little-endian float16 in base64, all in one
``<script type="application/json">`` (a data block: the browser does not run it, so the page's
Content-Security-Policy does not apply; ``<``, ``>`` and ``&`` are escaped in it). The script
decodes an image when first shown. Images wider than :data:`MAX_WIDTH` pixels keep every k-th
pixel in both directions (values unchanged, not filtered), and all of them a further k-th when the
whole would pass :data:`MAX_BYTES` (``budget_step``).

Size: a Case adds about 8 bytes × pixels × (1 + models with an image) (3 float16 a pixel, ×4/3 for
base64): 48 × 24 pixels and 12 models ≈ 120 kB (the quick suite's seven Cases ≈ 1 MB), 128 × 64
and 12 models ≈ 0.85 MB (the standard suite's 485 Cases would need 0.4 GB: decimated by 3 to fit
:data:`MAX_BYTES`).
"""

import base64
import json
import math
from typing import Any

import numpy as np

from skyref.validate import plots

MAX_WIDTH = 512
"""Pixels: wider images are decimated by a whole stride for the comparison."""

MAX_BYTES = 64 * 2 ** 20
"""The comparison's data at most (bytes): beyond it every image is decimated by a further whole
stride (``budget_step``), so that the standard suite's report stays a file a browser opens."""

BYTES_PER_PIXEL = 8
"""Bytes a pixel of one image adds: 3 float16 values, ×4/3 for base64."""

FLOAT16_MAX = 65504.0

STYLE = """
.cmp-controls{display:flex;flex-wrap:wrap;gap:.4em 1.2em;align-items:center;margin:.5em 0}
.cmp-stage{position:relative;display:inline-block;max-width:100%}
#cmp-canvas{display:block;max-width:100%;height:auto;image-rendering:pixelated;cursor:crosshair}
.cmp-line{position:absolute;top:0;bottom:0;width:2px;margin-left:-1px;background:#ff0;pointer-events:none}
#cmp-readout{min-height:4.5em;font-variant-numeric:tabular-nums}
"""

SCRIPT = r"""(function(){
var data=JSON.parse(document.getElementById('cmp-data').textContent);
function el(id){return document.getElementById(id);}
var caseSelect=el('cmp-case'),modelSelect=el('cmp-model'),view=el('cmp-view'),ev=el('cmp-ev'),
 evText=el('cmp-ev-value'),wipe=el('cmp-wipe'),line=el('cmp-line'),canvas=el('cmp-canvas'),
 readout=el('cmp-readout'),context=canvas.getContext('2d'),decoded={};
var WEIGHTS=[0.2126,0.7152,0.0722];
function half(h){var e=(h>>10)&31,f=h&1023,s=h&32768?-1:1;
 if(e===31)return f?NaN:s*Infinity;
 return e?s*(1+f/1024)*Math.pow(2,e-15):s*f*Math.pow(2,-24);}
function decode(text,scale){var bytes=atob(text),n=bytes.length>>1,out=new Float64Array(n),i;
 for(i=0;i<n;i++)out[i]=half(bytes.charCodeAt(2*i)|(bytes.charCodeAt(2*i+1)<<8))/scale;
 return out;}
function current(){return data[+caseSelect.value];}
function image(c,which){var key=caseSelect.value+':'+which,values,reference,i;
 if(!(key in decoded)){values=decode(which==='ref'?c.reference:c.models[+which][1],c.scale);
  if(which!=='ref'){reference=image(c,'ref');for(i=0;i<values.length;i++)values[i]+=reference[i];}
  decoded[key]=values;}
 return decoded[key];}
function tone(v,k){var d=Math.max(v,0)*k;d=d/(1+d);
 d=d<=0.0031308?12.92*d:1.055*Math.pow(d,1/2.4)-0.055;return Math.round(255*d);}
function model(c){return c.models.length?image(c,modelSelect.value):null;}
function split(c,m){if(!m||view.value==='reference')return c.width;
 return view.value==='wipe'?+wipe.value*c.width:0;}
function draw(){var c=current(),w=c.width,h=c.height,k=c.scale*Math.pow(2,+ev.value),ref=image(c,'ref'),
 m=model(c),left=split(c,m),picture=context.createImageData(w,h),p=picture.data,x,y,i,j,src,grey;
 for(y=0;y<h;y++)for(x=0;x<w;x++){src=x+0.5<left?ref:m;i=y*w+x;
  if(isNaN(src[3*i])||isNaN(src[3*i+1])||isNaN(src[3*i+2])){grey=(x+y)%2?96:128;
   p[4*i]=p[4*i+1]=p[4*i+2]=grey;}
  else for(j=0;j<3;j++)p[4*i+j]=tone(src[3*i+j],k);
  p[4*i+3]=255;}
 context.putImageData(picture,0,0);
 evText.textContent=(+ev.value>=0?'+':'')+ev.value+' EV';
 line.style.display=view.value==='wipe'?'block':'none';
 line.style.left=(100*wipe.value)+'%';}
function fillModels(){var c=current(),keep=modelSelect.selectedIndex>=0?
 modelSelect.options[modelSelect.selectedIndex].text:null,i,option;
 modelSelect.textContent='';
 for(i=0;i<c.models.length;i++){option=new Option(c.models[i][0],String(i));
  option.selected=c.models[i][0]===keep;modelSelect.appendChild(option);}
 modelSelect.disabled=!c.models.length;}
function setCase(){canvas.width=current().width;canvas.height=current().height;
 canvas.style.width=Math.max(512,Math.min(1024,4*current().width))+'px';fillModels();draw();}
function rgb(v){return Array.prototype.map.call(v,function(x){return isNaN(x)?'no value':x.toPrecision(4);})
 .join(', ');}
function luma(v){return WEIGHTS[0]*Math.max(v[0],0)+WEIGHTS[1]*Math.max(v[1],0)+WEIGHTS[2]*Math.max(v[2],0);}
function hover(event){var c=current(),box=canvas.getBoundingClientRect(),
 x=Math.min(c.width-1,Math.floor((event.clientX-box.left)/box.width*c.width)),
 y=Math.min(c.height-1,Math.floor((event.clientY-box.top)/box.height*c.height)),i=3*(y*c.width+x),
 r=image(c,'ref').subarray(i,i+3),m=model(c),lines=['pixel x '+x*c.step+', y '+y*c.step+
 ' (R, G, B: '+c.channels.join(', ')+'; '+c.unit+')','reference: '+rgb(r)],error;
 if(m){m=m.subarray(i,i+3);lines.push(modelSelect.options[modelSelect.selectedIndex].text+': '+rgb(m));
  error=(luma(m)-luma(r))/luma(r);
  lines.push('relative error (luminance-like): '+(isFinite(error)&&!isNaN(m[0]+m[1]+m[2])?
   (error>=0?'+':'')+(100*error).toPrecision(3)+' %':'no value'));}
 readout.textContent=lines.join('\n');}
data.forEach(function(c,i){caseSelect.appendChild(new Option(c.id,String(i)));});
caseSelect.addEventListener('change',setCase);
[modelSelect,view,ev,wipe].forEach(function(input){input.addEventListener('input',draw);});
el('cmp-toggle').addEventListener('click',function(){
 view.value=view.value==='reference'?'model':'reference';draw();});
canvas.addEventListener('mousemove',hover);
setCase();})();"""
"""Fills the selects from the data, draws the canvas on every change, reads the hovered pixel."""


def encoded(image: np.ndarray, scale: float) -> str:
    """``image`` × ``scale`` as little-endian float16 in base64 (module docstring); NaN stays NaN.

    Parameters
    ----------
    image : numpy.ndarray
        Values in the Case's units, any shape.
    scale : float
        The exposure (1/radiance units); the product is clipped to ±FLOAT16_MAX.

    Returns
    -------
    str
        ASCII base64.
    """
    values = np.clip(np.asarray(image, dtype=np.float64) * scale, -FLOAT16_MAX, FLOAT16_MAX)
    return base64.b64encode(values.astype("<f2").tobytes()).decode("ascii")


def decoded(text: str, scale: float, shape: tuple[int, ...]) -> np.ndarray:
    """The values :func:`encoded` holds, as the page reads them.

    Parameters
    ----------
    text : str
        :func:`encoded`'s base64.
    scale : float
        The exposure it was encoded with (1/radiance units).
    shape : tuple of int
        The image's shape.

    Returns
    -------
    numpy.ndarray
        float64 of ``shape`` in the Case's units.
    """
    return np.frombuffer(base64.b64decode(text), dtype="<f2").astype(np.float64).reshape(shape) / scale


def stride(width: int) -> int:
    """The decimation step of an image ``width`` pixels wide (1 up to :data:`MAX_WIDTH`).

    Parameters
    ----------
    width : int
        Image width (pixels).

    Returns
    -------
    int
        The step, ≥ 1.
    """
    return -(-width // MAX_WIDTH)


def _images(result, order: list[str]) -> list[tuple[str, np.ndarray]]:
    """The models of ``order`` with an image of the reference's shape, as (name, image)."""
    shape = np.shape(result.reference.radiance)
    return [(name, result.models[name].image) for name in order
            if name in result.models and result.models[name].image is not None
            and np.shape(result.models[name].image) == shape]


def budget_step(results: list, order: list[str]) -> int:
    """The extra decimation step that keeps the whole comparison under :data:`MAX_BYTES`.

    Parameters
    ----------
    results : list of CaseResult
        The run's results.
    order : list of str
        The models in the report's order.

    Returns
    -------
    int
        ≥ 1; 1 when it fits (the quick suite; 3 for the standard suite's 485 Cases).
    """
    size = sum(BYTES_PER_PIXEL * (np.size(r.reference.radiance) // 3 // stride(np.shape(r.reference.radiance)[1]) ** 2)
               * (1 + len(_images(r, order))) for r in results)
    return max(1, math.ceil(math.sqrt(size / MAX_BYTES)))


def case_data(result, order: list[str], extra_step: int = 1) -> dict[str, Any]:
    """The data of one ``CaseResult`` for the page.

    Parameters
    ----------
    result : CaseResult
        The Case.
    order : list of str
        The models in the report's order.
    extra_step : int
        Further decimation (``budget_step``).

    Returns
    -------
    dict
        id, size, stride, exposure (``scale``, 1/radiance units), unit and channel names, the reference and
        every model of ``order`` with an image of the reference's shape ([name, model − reference]), each
        from :func:`encoded`, NaN where it has no value.
    """
    reference = np.asarray(result.reference.radiance, dtype=np.float64)
    step = stride(reference.shape[1]) * extra_step
    scale = plots.reference_exposure(result)
    shown = reference[::step, ::step]
    return {"id": str(result.case_id), "width": shown.shape[1], "height": shown.shape[0], "step": step,
            "scale": scale, "unit": plots.radiance_unit(result.case.mode), "channels": plots.channel_names(result.case),
            "reference": encoded(shown, scale),
            "models": [[str(name), encoded(np.asarray(image, dtype=np.float64)[::step, ::step] - shown, scale)]
                       for name, image in _images(result, order)]}


def data_json(results: list, order: list[str]) -> str:
    """The JSON of every Case's :func:`case_data`, safe inside ``<script>`` (``<``, ``>``, ``&`` escaped).

    Parameters
    ----------
    results : list of CaseResult
        The run's results.
    order : list of str
        The models in the report's order.

    Returns
    -------
    str
        JSON.
    """
    step = budget_step(results, order)
    text = json.dumps([case_data(result, order, step) for result in results], separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def section(results: list, order: list[str]) -> str:
    """The "Compare" section (module docstring); "" without Cases. :data:`SCRIPT` must follow it in the page.

    Parameters
    ----------
    results : list of CaseResult
        The run's results.
    order : list of str
        The models in the report's order.

    Returns
    -------
    str
        HTML.
    """
    if not results:
        return ""
    return "\n".join([
        '<section id="compare"><h2>Compare</h2>',
        '<p class="small">One Case at a time: the reference against a model, tone-mapped as the thumbnails '
        "at the reference's exposure times 2^EV. Wipe: reference on the left of the line, model on the "
        "right. Hover a pixel for its values and the relative error of the luminance-like value; a grey "
        "checker has no value (not scored or not covered).</p>",
        '<div class="cmp-controls">',
        '<label>Case <select id="cmp-case"></select></label>',
        '<label>model <select id="cmp-model"></select></label>',
        '<label>show <select id="cmp-view"><option value="model">model</option>'
        '<option value="reference">reference</option><option value="wipe">wipe: reference | model</option>'
        "</select></label>",
        '<button type="button" id="cmp-toggle">toggle reference / model</button>',
        '<label>wipe <input type="range" id="cmp-wipe" min="0" max="1" step="0.001" value="0.5"></label>',
        '<label>exposure <input type="range" id="cmp-ev" min="-10" max="10" step="0.5" value="0"> '
        '<output id="cmp-ev-value">+0 EV</output></label>',
        "</div>",
        '<div class="cmp-stage"><canvas id="cmp-canvas"></canvas><div class="cmp-line" id="cmp-line"></div></div>',
        '<pre id="cmp-readout" class="small">Hover over the image for a pixel\'s values.</pre>',
        f'<script type="application/json" id="cmp-data">{data_json(results, order)}</script>',
        "</section>"])
